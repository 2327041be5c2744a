"""The signals the grasping code logs through the run context, for the `topics` table of every
stage that grasps (see devstages.topic_schema.message_schema)."""

from __future__ import annotations

# what each touch pad feels, as world.touch() reads it: [{name, force_n}] (the robot names its pads)
TOUCH = [{"name": "string", "force_n": "number"}]

TOPICS = {
    "servo": {"trial": "integer", "step": "integer", "phase": "string", "y_px": ["number"],
              "y_target_px": ["number"], "error_px": "number", "condition?": "number",
              "touch": TOUCH},
    "attempt": {"trial": "integer", "attempt": "integer", "touched": "boolean",
                "touched_by": "string", "aligned": "boolean", "held_felt": "boolean",
                "servo_steps": "integer", "object_belief_m": ["number"], "touch": TOUCH},
    "touch": {"phase": "string", "pads": TOUCH},
}
