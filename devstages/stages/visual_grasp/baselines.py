"""The open-loop baselines of stage `visual_grasp`, run on the same placement as the servo: the
same reflex, push-through and restarts, no vision once the arm moves. Two aims:

- `map`: the arm-head map's target (`Perceived.target_m`), D5.2's crude reach;
- `model`: the servo's own target, the self-calibrated stereo point (`Perceived.position_m`),
  through the robot's own (possibly erred) arm model: the strong baseline, which isolates what
  closing the loop adds over knowing where the object is.
"""

from __future__ import annotations

import numpy as np

AIMS = {"map": lambda seen: seen.target_m, "model": lambda seen: seen.position_m}


def open_loop_grasp(ctx, bench, seen, start, aim: str, attempts: int) -> dict:
    """Up to `attempts` open-loop grasps (restarting after one the hand felt fail, the object
    found again where it now lies); returns lifted_hand, attempts, first_reach_error_m. Scoring
    the hold is left to the caller (truth)."""
    world = ctx.world
    out = {"attempts": 0, "lifted_hand": False}
    for attempt in range(attempts):
        out["attempts"] = attempt + 1
        last = attempt + 1 == attempts
        lifted_hand, error_m = _attempt(ctx, bench, AIMS[aim](seen), start, last)
        if attempt == 0:
            out["first_reach_error_m"] = error_m
        out["lifted_hand"] = lifted_hand
        if last or (lifted_hand and bench.feels_held(world)):
            break
        bench.withdraw(ctx, 0.0 if lifted_hand else bench.p.via_height_m)
        seen = bench.perceive(ctx, seen.colour, neck=seen.neck_rad, eyes=seen.eyes_rad)
        if seen is None:
            out["lifted_hand"] = False
            break
    return out


def _attempt(ctx, bench, aim_m, start, last: bool) -> tuple[bool, float]:
    """One open-loop reach + reflex: on touch, close and lift (not lifting jaws that closed on
    nothing unless it is the `last` attempt). (the hand lifted, palm-to-aim error after the
    reach, truth: for scoring only)."""
    p, world = bench.p, ctx.world
    grasp, pre, via, axis = bench.grasp_plan(aim_m)
    horizontal = np.array([axis[0], axis[1], 0.0]) / max(np.hypot(axis[0], axis[1]), 1e-9)
    push, _ = bench.family.solve(bench.family.hand_position(grasp)
                                 + p.push_through_m * horizontal, grasp)
    bench.reach_pregrasp(ctx, pre, via)
    move = bench.reach(ctx, bench.family.posture(grasp), reflex=True)
    error_m = bench._score_reach(world, start)
    if not move.touched:
        move = bench.reach(ctx, bench.family.posture(push), reflex=True)
    if not move.touched:
        return False, error_m
    return bench.close_lift_hold(ctx, move.touch_step, lift_empty=last)["lifted_hand"], error_m
