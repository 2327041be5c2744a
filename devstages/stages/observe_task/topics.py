"""What observe_task logs: the tracker every frame, each key point it found, and each
demonstration's scores (with the demonstrator's true and estimated facing, and whether two
objects were painted one colour) with the task description it made of it."""

from __future__ import annotations

_RELATIONS = [{"name": "string", "relations": [
    {"subject": "string", "relation": "string", "objects": ["string"]}]}]

TOPICS = {
    "tracks": {"demonstration": "integer", "frame": "integer", "quiet": "boolean",
               "all_static": "boolean", "hand_still": "boolean", "occluded": ["integer"],
               "hand": {"seen": "boolean", "position_m?": ["number"],
                        "velocity_m_s?": ["number"]},
               "tracks": [{"id": "integer", "colour": "string", "state": "string",
                           "seen": "boolean", "occluded": "boolean", "position_m": ["number"],
                           "velocity_m_s": ["number"], "sigma_m?": "number"}]},
    "task_point": {"demonstration": "integer", "index": "integer", "frame": "integer",
                   "step": "string", "moved": ["integer"], "relations": _RELATIONS},
    "demonstration": {
        "demonstration": "integer", "attempt": "integer", "frames": "integer",
        "keyframe_precision?": "number", "keyframe_recall?": "number",
        "relation_accuracy?": "number", "track_id_switches": "integer",
        "occluded_frames": "integer", "shape_accuracy?": "number",
        "painted": "boolean", "objects_sharing_colour": "integer",
        "viewpoint_true_deg": "number", "viewpoint_seen_deg": "number",
        "viewpoint_error_deg": "number", "viewpoint_frames": "integer",
        "description": {
            "viewers": [{"name": "string", "yaw_rad": "number"}], "margin_m": "number",
            "frames": "integer",
            "objects": [{"name": "string", "colour": "string", "shape": "string",
                         "track": "integer"}],
            "task_points": [{
                "index": "integer", "frame": "integer", "time_s": "number", "step": "string",
                "moved": ["string"],
                "positions_m": [{"name": "string", "position_m": ["number"]}],
                "relations": _RELATIONS,
                "absolute_m": [{"name": "string",
                                "viewers": [{"name": "string", "xy_m": ["number"]}]}]}]}},
}
