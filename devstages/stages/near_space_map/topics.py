"""What near_space_map logs: the head calibration looks, each scene and what the explore and
foveate steps detected, the map built, and how each scene scored (the configured scene of
world.reset is marked `configured` instead of a trial number)."""

from __future__ import annotations

from devstages.perception.head_calibration import FixationCorrection

_DETECTION = {"colour": "string", "left_centroid_px": ["number"],
              "right_centroid_px": ["number"], "area_px": "number", "channel": "number",
              "disparity_px": "number", "channel_depth_m": "number", "point_m": ["number"],
              "border": "boolean"}
_SHAPE_SCORES = {"axis_ratio?": "number", "fill?": "number", "aspect?": "number",
                 "flat?": "number", "spread?": "number"}
_TRIAL = {"trial?": "integer", "configured?": "boolean"}

TOPICS = {
    "calibration_look": {"posture": "integer", "fixated": "boolean", "arm_rad": ["number"]},
    "calibration": {"neck_offset_rad": ["number"], "eyes_offset_rad": ["number"],
                    "residual_m?": "number", "residual_before_m?": "number",
                    "samples": "integer"},
    "fixation_correction": FixationCorrection.fields(),
    "scene": {"trial": "integer", "objects": [{
        "name": "string", "colour": "string", "shape": "string", "position_m": ["number"],
        "hidden_fraction": "number", "reachable": "boolean", "behind?": "string"}]},
    # a glance while exploring (its objects), or a foveation step (one object's fields)
    "detections": {**_TRIAL, "phase": "string", "glance?": "integer",
                   "neck_rad?": ["number"], "eyes_rad?": ["number"],
                   "objects?": [_DETECTION], "step?": "integer", "error_px?": "number",
                   **{k + "?": v for k, v in _DETECTION.items()}},
    "stereo_alignment": {**_TRIAL, "vertical_offset_px?": "number", "samples": "integer"},
    "near_space_map": {**_TRIAL, "kind": "string", "objects": [{
        "id": "integer", "colour": "string", "rgb": ["number"], "shape": "string",
        "head_coords": ["number"], "head_rad": ["number"], "eyes_rad": ["number"],
        "position_m": ["number"], "apparent_size_px": "number", "size_m": "number",
        "reachable": "boolean", "reach_margin?": "number",
        "extra": {"foveation_steps": "integer", "centred": "boolean", "distance_m": "number",
                  "position_head_model_m": ["number"], "shape_scores": _SHAPE_SCORES}}],
        "candidates": "integer", "images": "integer"},
    "trial": {**_TRIAL, "true": "integer", "mapped": "integer", "tp": "integer",
              "matches": [{"true": "string", "mapped_id?": "integer", "colour": "string",
                           "error_cm": "number",
                           "reach_true": "boolean", "reach_mapped": "boolean",
                           "reach_margin_cm?": "number", "shape_true": "string",
                           "shape_mapped": "string", "size_true_m": "number",
                           "size_mapped_m": "number", "hidden_fraction": "number",
                           "shape_features": _SHAPE_SCORES}],
              "missed": [{"name": "string", "colour": "string", "position_m": ["number"],
                          "hidden_fraction": "number"}],
              "false": [{"colour": "string", "position_m": ["number"]}]},
    # a reach for a mapped object, to test its in/out judgement (truth: where the palm got)
    "reach_check": {"trial": "integer", "object": "string", "mapped_id": "integer",
                    "judged_reachable": "boolean", "truly_reachable": "boolean",
                    "distance_cm": "number", "confirmed": "boolean"},
}


def trial_fields(trial) -> dict:
    """{"trial": n} for a scene's trial number, {"configured": true} for the configured scene."""
    return {"trial": trial} if isinstance(trial, int) else {"configured": True}
