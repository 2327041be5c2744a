"""What arm_head_map logs: its gaze steps, each babbled sample, the learning curve and the
reach and look tests."""

from __future__ import annotations

from devstages.control.gaze_loop import GazeObservation

_GAZE = {k if k.endswith("?") else k + "?": v for k, v in GazeObservation.MESSAGE_FIELDS.items()}

TOPICS = {
    # step 0 ("look") has the blobs only; later steps the whole observation
    "gaze": {"what": "string", "step": "integer", "phase?": "string", **_GAZE},
    "sample": {"babbling": "string", "index": "integer", "z": ["number"], "arm_rad": ["number"],
               "arrived": "boolean", "found": "boolean", "frames": "integer",
               "head_coords?": ["number"], "fixation_point_m?": ["number"],
               "neck_rad?": ["number"], "eyes_rad?": ["number"]},
    "learning_curve": {"babbling": "string", "samples": "integer",
                       "reach_error_cm?": "number"},
    "reach_targets": {"targets_m": [{"x": "number", "y": "number", "z": "number"}],
                      "drawn": "integer", "unreachable": "integer", "too_low": "integer",
                      "kept": "integer"},
    # `skipped` (and nothing else) when babbling found no hand
    "reach_test": {"test?": "integer", "head_coords?": ["number"], "arm_rad?": ["number"],
                   "target_m?": ["number"], "error_cm?": "number",
                   "coverage_margin_m?": "number", "skipped?": "string"},
    "look_test": {"test": "integer", "arm_rad": ["number"], "error_px?": "number",
                  "in_image": "boolean"},
}
