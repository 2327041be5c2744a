"""What vergence logs: every gaze step (fixating, then pursuing) and one message per trial."""

from __future__ import annotations

from devstages.control.gaze_loop import GazeObservation

TOPICS = {
    "gaze": {"trial": "integer", "phase": "string", "step": "integer",
             "true_error_px?": "number", "target_true_m?": ["number"],
             **GazeObservation.MESSAGE_FIELDS},
    "trial": {"trial": "integer", "attempt": "integer", "target_m": ["number"],
              "moving": "boolean", "fixation_error_px?": "number",
              "fixation_error_deg?": "number", "settle_steps?": "number",
              "depth_error_cm?": "number", "true_depth_error_cm?": "number",
              "gaze_shift_deg?": "number", "eye_eccentricity_deg?": "number",
              "fixated": "boolean", "searched": "boolean", "steps": "integer",
              "pursuit_error_px?": "number"},
}
