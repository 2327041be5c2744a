"""What imitate_task logs: the reachable region, each task, step, plan and pick, the partner's
turns, and the grasping code's signals (devstages.grasping.topics). Objects, robot links and
touch pads keyed by name in the stage's own records are logged as lists of {name, ...}."""

from __future__ import annotations

from devstages.grasping.topics import TOPICS as GRASP_TOPICS, TOUCH
from devstages.topic_schema import named

_XY = [{"name": "string", "xy_m": ["number"]}]
# where an object is and which robot links touch it (the pick-and-place diagnosis)
_OBJECT_STATE = {"xyz_m": ["number"], "tilt_rad": "number", "yaw_rad": "number",
                 "touching": ["string"], "others": _XY}
_LAYOUT_SCORE = {"ok": "boolean", "right?": "integer", "judged?": "integer", "true_xy?": _XY}

TOPICS = {
    **GRASP_TOPICS,
    "region": {"cells": [{"x_m": "number", "y_m": "number"}], "x_m": ["number"],
               "y_m": ["number"],
               "approach_yaw_nodes": [{"x_m": "number", "y_m": "number", "yaw_rad": "number"}]},
    "turn": {"event": "string", "who": "string", "t_s": "number"},
    # a task laid out (its turn, initial layout and outcome), or one that could not be
    "task": {"task": "integer", "laid_out?": "boolean", "problem?": "string",
             "turn?": {"seen_end": "boolean", "t_end_s?": "number", "frames?": "integer"},
             "t_act_s?": "number", "initial?": _LAYOUT_SCORE, "t_done_s?": "number",
             "overlap_s?": "number", "latency_s?": "number", "success?": "boolean",
             "demonstration?": "integer", "final_right?": "integer", "final_judged?": "integer",
             # each true step of the demonstration, scored (truth)
             "true_steps?": [{"state": "integer", "kind": "string", "moved": ["string"],
                              "attempted": "boolean", "ok": "boolean",
                              "robot_step?": "integer", "right?": "integer", "judged?": "integer",
                              "error_m?": "number", "others_moved_m?": "number"}]},
    "plan": {"task": "integer", "index": "integer", "attempt": "integer", "kind": "string",
             "keep_out_slack_m": "number", "movers": ["string"],
             "wanted": [{"slot": "string", "objects": ["string"], "answer": "string"}],
             "seen_m": _XY, "preferred_m": _XY, "targets_m": _XY,
             "moves": [{"object": "string", "x_m": "number", "y_m": "number"}]},
    "step": {"task": "integer", "index": "integer", "kind": "string", "moved": ["string"],
             "planned": "boolean", "corrections": "integer", "targets_own_m?": _XY,
             "own_misses_m?": ["number"], "self_check": "boolean", "own_ok": "boolean",
             "right": "integer", "judged": "integer", "exact": "boolean",
             "depth_right": "integer", "depth_judged": "integer", "true_xy": _XY,
             "true_before_m": _XY, "true_after_m": _XY, "absolute_shift_m?": "number"},
    "pick": {
        "object": "string", "found": "boolean", "touched": "boolean", "held": "boolean",
        "feels_held": "boolean", "goal_xy": ["number"], "made_room_for?": "string",
        "out_of_reach?": "boolean", "believed_m?": ["number"], "blocked_by?": "string",
        "phases": [{"name": "string", **_OBJECT_STATE}],
        "attempts": [{
            "touched?": "boolean", "aligned?": "boolean", "touched_by?": "string",
            "final_alignment_px?": "number", "servo_steps?": "integer",
            "at_touch": {"palm_minus_object_m": ["number"],
                         "touching": [{"name": "string", "links": ["string"]}]},
            "short_m?": "number", "closed_untouched?": "boolean", "neighbour_near?": "boolean",
            "in_way?": ["string"], "early?": "boolean", "felt?": TOUCH,
            "after_let_go?": _OBJECT_STATE}],
        "solve_error_m?": "number", "stays": "boolean"},
}


def _state(state: dict) -> dict:
    out = {k: v for k, v in state.items() if k != "others_xy_m"}
    out["others"] = named(state.get("others_xy_m", {}), "xy_m")
    return out


def _attempt(record: dict) -> dict:
    out = dict(record)
    if "at_touch" in out:
        touch = out["at_touch"]
        out["at_touch"] = {**touch, "touching": named(touch.get("touching", {}), "links")}
    if "felt" in out:
        out["felt"] = named(out["felt"], "force_n")
    if "after_let_go" in out:
        out["after_let_go"] = _state(out["after_let_go"])
    return out


def loggable_pick(out: dict) -> dict:
    """A pick's record as logged: phases, touches and neighbours as lists of {name, ...}."""
    return {**out, "phases": [{"name": phase, **_state(state)}
                              for phase, state in out.get("phases", {}).items()],
            "attempts": [_attempt(a) for a in out.get("attempts", [])]}


def loggable_positions(message: dict, *keys: str) -> dict:
    """`message` with each of `keys` (name -> xy) as a list of {name, xy_m}."""
    return {**message, **{k: named(message[k], "xy_m") for k in keys if k in message}}


def loggable_task(out: dict) -> dict:
    message = {k: v for k, v in out.items() if k != "steps"}
    if "initial" in message:
        message["initial"] = loggable_positions(message["initial"], "true_xy")
    return message
