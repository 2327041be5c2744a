"""Reachability tested by reaching: the robot reaches for a sample of the objects it judged in
and out of reach, through its arm-head map (as the open-loop `reach` stage does), in physics,
and the truth says where the palm got to.

The robot's side (`reach_for`) uses only its map of the object (the head model's point), its
arm-head map, its own arm and marker chains and its joint readings; the experimenter's side
(`_setup_reach_sample`, `_score_reach`) picks the sample from the scored matches and reads the
true palm and object centre. A judgement is confirmed when a judged-reachable object was
reached (the palm ended within `reach_check_tolerance_m` of its surface) or a
judged-unreachable one was not.

The truth measures from the object's surface: the palm aims at the centre raised by the lift
(the point the judgement is about), and on a tall object it stops on the top.
"""

from __future__ import annotations

import numpy as np

from devstages.control.vite import Vite

ARM = "arm"
VIA_UP_M = 0.06  # the palm passes this far above its goal (clear of the objects on the way)
MOVE_S = 1.2  # time allowed for each leg of the reach
SETTLE_S = 0.2  # the servos catch up before the palm is read
ARRIVED_RAD = 0.01  # a leg ends once the VITE is this close to its posture


def _setup_reach_sample(rng, matches: list[dict], mapped_objects, per_class: int) -> list[tuple]:
    """Up to `per_class` matched objects judged reachable and as many judged unreachable, at
    random: (match, mapped object) pairs. Unmatched detections have no true object to score."""
    by_id = {o.id: o for o in mapped_objects}
    sample = []
    for judged in (True, False):
        pool = [m for m in matches if m["reach_mapped"] == judged and m.get("mapped_id") in by_id]
        for i in rng.permutation(len(pool))[:per_class]:
            sample.append((pool[int(i)], by_id[pool[int(i)]["mapped_id"]]))
    return sample


def reach_for(world, arm_head_map, obj, lift_m: float, control_period_s: float) -> np.ndarray:
    """Open loop through the arm-head map: the posture that puts the palm (own chains) at the
    mapped point raised by lift_m, reached with joint-space VITE from where the arm is over a
    via point above the goal. Returns the posture commanded."""
    point = np.asarray(obj.extra["position_head_model_m"], float) + [0.0, 0.0, lift_m]
    marker, palm = world.chain("hand_marker"), world.chain("hand")
    q_goal, _ = arm_head_map.arm_for_palm_point(point, marker, palm)
    q_via, _ = arm_head_map.arm_for_palm_point(point + [0.0, 0.0, VIA_UP_M], marker, palm)
    n = max(1, int(round(control_period_s / world.dt_s)))
    for q_target in (q_via, q_goal):
        if not np.all(np.isfinite(q_target)):
            return q_target
        _move(world, q_target, n, control_period_s)
    world.step(int(round(SETTLE_S / world.dt_s)))
    return q_goal


def _setup_arm(world, q_rad) -> None:
    """The experimenter puts the arm in a posture: raised above the table before a reach (as
    the reaching stages start; a hanging arm would catch the table's edge from below), back at
    rest after it (out of the eyes' way)."""
    world.set_joints(ARM, np.asarray(q_rad, float))


def _move(world, q_target, n: int, control_period_s: float) -> None:
    vite = Vite(world.read_joints(ARM), np.asarray(q_target, float), alpha=0.32, beta=0.08)
    for _ in range(int(round(MOVE_S / control_period_s))):
        world.command_joints(ARM, vite.step())
        world.step(n)
        if float(np.max(np.abs(vite.position - vite.target))) < ARRIVED_RAD:
            break


def _score_reach(world, name: str) -> float:
    """Distance (m) of the true palm from the true object's surface (its centre less half its
    largest extent; 0 inside): a palm stopped on the top of a tall object got there."""
    spec = world.experimenter.object_spec(name)
    centre = np.asarray(world.truth.object_position(name), float)
    half_m = 0.5 * max(spec.size_m, getattr(spec, "height_m", 0.0) or 0.0)
    return max(0.0, float(np.linalg.norm(world.truth.hand_position() - centre)) - half_m)


def confirmed(judged_reachable: bool, distance_m: float, tolerance_m: float) -> bool:
    """The reach agrees with the judgement: reached when judged in, not reached when judged out."""
    return (distance_m <= tolerance_m) == judged_reachable


def pooled_checks(checks: list[dict]) -> dict[str, float]:
    """Metrics of the reaches: the confirmed rate (undefined without reaches: a gate on it
    fails), and per judged class the sample and how many of it the reaches confirmed."""
    inside = [c for c in checks if c["judged_reachable"]]
    outside = [c for c in checks if not c["judged_reachable"]]
    return {"reachability_confirmed_rate": float(np.mean([c["confirmed"] for c in checks]))
            if checks else float("nan"),
            "reachability_checks_in": float(len(inside)),
            "reachability_confirmed_in": float(sum(c["confirmed"] for c in inside)),
            "reachability_checks_out": float(len(outside)),
            "reachability_confirmed_out": float(sum(c["confirmed"] for c in outside))}
