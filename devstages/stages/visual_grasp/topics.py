"""What visual_grasp logs: one message per training trial, one per held-out grasp, and the
grasping code's servo, attempt and touch signals (devstages.grasping.topics)."""

from __future__ import annotations

from devstages.grasping.topics import TOPICS as GRASP_TOPICS

# the counts a trial has only when a touch came (-1 in the trial's own record)
_STEPS_IF_TOUCHED = ("touch_step", "touch_to_close_steps")

TOPICS = {
    **GRASP_TOPICS,
    "trial": {
        "trial": "integer", "object": "string", "found": "boolean", "lifted": "boolean",
        "open_loop_lifted": "boolean", "attempts": "integer", "open_loop_attempts": "integer",
        "model_open_loop_lifted": "boolean", "model_open_loop_attempts": "integer",
        "object_belief_error_m?": "number", "open_loop_reach_error_m?": "number",
        "open_loop_first_lifted?": "boolean", "model_open_loop_reach_error_m?": "number",
        "model_open_loop_first_lifted?": "boolean", "probes?": "integer", "touched?": "boolean", "touch_step?": "integer",
        "aligned?": "boolean", "servo_steps?": "integer", "explored?": "boolean",
        "final_alignment_px?": "number", "touched_by?": "string", "condition?": "number",
        "touch_to_close_steps?": "integer", "lifted_hand?": "boolean",
        "grasp_touched?": "boolean", "held_felt?": "boolean", "min_rise_m?": "number",
        "first_lifted?": "boolean"},
    # one grasp of a held-out placement by the memory frozen at a checkpoint (servo_steps
    # without the exploratory probes, counted apart)
    "heldout": {
        "placement": "integer", "checkpoint": "integer", "object": "string", "found": "boolean",
        "lifted": "boolean", "aligned?": "boolean", "probes?": "integer", "explored?": "boolean",
        "servo_steps?": "integer", "memory_size?": "integer", "final_alignment_px?": "number"},
}


def loggable_trial(out: dict) -> dict:
    """A trial's record as logged: without the servo's per-step errors (the servo topic has
    them) and without the step counts of a touch that never came."""
    return {k: v for k, v in out.items()
            if k != "servo_errors" and not (k in _STEPS_IF_TOUCHED and v < 0)}
