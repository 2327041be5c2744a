"""Scoring of stage `imitate_task` (ground truth: read only in `score*` / `measure*`) and its
metrics: a key point is reproduced when every stated relation holds among the true object
positions; an absolute step also when the moved object is within `absolute_tolerance_m` of its
planned place; turn overlap and latency from the demonstrator's timeline."""

from __future__ import annotations

import numpy as np

from devstages.imitation.placement import reproduced, stated
from devstages.metrics.motion import MOVING_M_S

TRUTH_SLOT_BAND_M = 0.0  # truth scoring: the relation as the description states it, no band


class TaskScorer:
    """The truth about a task's objects (`scene`: the description's name -> the scene's object)
    and the stage's metrics; `params` say which relations count and the tolerances."""

    def __init__(self, params) -> None:
        self.params = params

    def measure_positions(self, world, scene: dict) -> dict:
        return {n: world.truth.object_position(o)[:2].copy() for n, o in scene.items()}

    def measure_object(self, world, scene_name: str, scene: dict) -> dict:
        """Where the object truly is, how far it leans (rad between its axis and the vertical)
        and how it is turned about the vertical (yaw, rad: a cube's faces against the jaws),
        and which robot links touch it: the pick-and-place diagnosis."""
        pose = world.truth.object_pose(scene_name)
        tilt = float(np.arccos(np.clip(pose[2, 2], -1.0, 1.0)))
        others = {o: world.truth.object_position(o)[:2].round(4).tolist()
                  for o in scene.values() if o != scene_name}
        yaw = float(np.arctan2(pose[1, 0], pose[0, 0]))
        return {"xyz_m": pose[:3, 3].tolist(), "tilt_rad": tilt, "yaw_rad": yaw,
                "touching": sorted(world.truth.touching(scene_name)), "others_xy_m": others}

    def measure_touch(self, world, scene_name: str, scene: dict) -> dict:
        """At the reflex: the true palm centre against the object, and which objects the robot
        touches (the pick diagnosis)."""
        palm = world.truth.hand_position()
        obj = world.truth.object_position(scene_name)
        others = {n: sorted(world.truth.touching(o)) for n, o in scene.items()}
        return {"palm_minus_object_m": (palm - obj).tolist(),
                "touching": {n: v for n, v in others.items() if v}}

    def score_layout(self, world, scene, wanted) -> dict:
        true_xy = self.measure_positions(world, scene)
        right, judged = reproduced(true_xy, stated(wanted), tuple(self.params.relation_kinds), 0.03,
                                   TRUTH_SLOT_BAND_M)
        return {"ok": bool(right == judged), "right": right, "judged": judged,
                "true_xy": {n: v.tolist() for n, v in true_xy.items()}}

    def score_held(self, world, scene_name: str) -> bool:
        top = world.experimenter.table_top_z_m() or 0.0
        pos = world.truth.object_position(scene_name)
        return bool(pos[2] - top > 0.05 and len(world.truth.touching(scene_name)) > 0)

    def score_resting(self, world, scene_name: str) -> bool:
        """On the table, still, and touched by nothing of the robot's."""
        top = world.experimenter.table_top_z_m() or 0.0
        pos = world.truth.object_position(scene_name)
        return bool(abs(pos[2] - top) < 0.08 and len(world.truth.touching(scene_name)) == 0)

    def score_step(self, world, scene, wanted, point, before_true, start_own, targets_own,
                    preferred) -> dict:
        true_xy = self.measure_positions(world, scene)
        kinds = tuple(self.params.relation_kinds)
        right, judged = reproduced(true_xy, stated(wanted), kinds, 0.03, TRUTH_SLOT_BAND_M)
        e_right, e_judged = reproduced(true_xy, wanted, kinds, 0.03, TRUTH_SLOT_BAND_M)
        d_right, d_judged = reproduced(true_xy, wanted, ("depth",), 0.03, TRUTH_SLOT_BAND_M)
        out = {"ok": bool(right == judged), "right": right, "judged": judged,
               "exact": bool(e_right == e_judged),
               "depth_right": d_right, "depth_judged": d_judged,
               "true_xy": {n: v.tolist() for n, v in true_xy.items()}}
        if point["step"] == "absolute" and not targets_own:
            out["ok"] = False  # nothing was placed: the absolute position was not mimicked
        if point["step"] == "absolute" and targets_own and start_own is not None:
            errors, shifts = [], []
            for n, target in targets_own.items():
                planned = np.asarray(target) - start_own[n]
                errors.append(float(np.linalg.norm(true_xy[n] - (before_true[n] + planned))))
                if n in preferred:
                    shifts.append(float(np.linalg.norm(np.asarray(target) - preferred[n])))
            out["placement_error_m"] = float(np.mean(errors))
            out["ok"] = bool(out["ok"] and out["placement_error_m"]
                             <= self.params.absolute_tolerance_m)
            if shifts:
                out["absolute_shift_m"] = float(np.mean(shifts))
        return out

    def measure_turn(self, world, t_act: float, t_done: float) -> dict:
        """Overlap and latency from the demonstrator's timeline (ground truth), with the reach
        game's notion of moving: the hand faster than MOVING_M_S (a min-jerk movement's
        imperceptible tail does not count)."""
        if not self.params.turn_taking:
            return {"overlap_s": 0.0, "latency_s": None}
        overlap, start, rest_end = 0.0, None, None
        for e in world.demonstrator.timeline:
            if e["event"] == "move_start":
                start = e
            elif e["event"] == "move_end" and start is not None:
                lo, hi = _moving_interval(start["t_s"], e["t_s"], start.get("hand_m"),
                                          e.get("hand_m"))
                overlap += max(0.0, min(hi, t_done) - max(lo, t_act))
                if hi <= t_act + 1e-9 or lo < t_act:
                    rest_end = hi
                start = None
        if start is not None:  # still moving when the robot's turn ended
            overlap += max(0.0, t_done - max(start["t_s"], t_act))
        return {"overlap_s": float(overlap),
                "latency_s": None if rest_end is None else float(t_act - rest_end)}

    # ---- metrics ---------------------------------------------------------------------------------
    def metrics(self, tasks, images_rendered: int) -> dict[str, float]:
        nan = float("nan")
        steps = [s for t in tasks for s in t["steps"]]
        picks = [k for s in steps for k in s["picks"]]

        def rate(items, key="ok"):
            return float(np.mean([bool(i.get(key, False)) for i in items])) if items else nan

        absolute = [s for s in steps if s["kind"] == "absolute"]
        relational = [s for s in steps if s["kind"] != "absolute"]
        errors = [s["placement_error_m"] for s in absolute if "placement_error_m" in s]
        shifts = [s["absolute_shift_m"] for s in absolute if "absolute_shift_m" in s]
        d_judged = sum(s["depth_judged"] for s in steps)
        latencies = [t["latency_s"] for t in tasks if t.get("latency_s") is not None]
        return {
            "task_success_rate": rate(tasks, "success"),
            "step_success_rate": rate(steps),
            "placement_error_cm": 100 * float(np.median(errors)) if errors else nan,
            "relational_step_success_rate": rate(relational),
            "exact_step_success_rate": rate(steps, "exact"),
            "absolute_step_success_rate": rate(absolute),
            "initial_point_rate": float(np.mean([t["initial"]["ok"] for t in tasks])),
            "self_check_agreement": float(np.mean([s["self_check"] == s["ok"] for s in steps]))
            if steps else nan,
            "depth_relation_rate": float(sum(s["depth_right"] for s in steps) / d_judged)
            if d_judged else nan,
            "absolute_shift_cm": 100 * float(np.median(shifts)) if shifts else nan,
            "pick_success_rate": rate(picks, "held"),
            "place_stay_rate": rate([k for k in picks if k.get("feels_held")], "stays"),
            "corrections_used": float(sum(s["corrections"] for s in steps)),
            "unplanned_steps": float(sum(not s["planned"] for s in steps)),
            "turn_overlap_s": float(sum(t["overlap_s"] for t in tasks)),
            "response_latency_s": float(np.median(latencies)) if latencies else nan,
            "turns_seen_rate": float(np.mean([t["turn"]["seen_end"] for t in tasks]))
            if self.params.turn_taking else nan,
            "tasks": float(len(tasks)),
            "steps": float(len(steps)),
            "picks": float(len(picks)),
            "images_rendered": float(images_rendered),
        }


def _moving_interval(t0: float, t1: float, p0, p1) -> tuple[float, float]:
    """The part of a min-jerk movement from p0 to p1 (t0..t1) faster than MOVING_M_S."""

    duration = t1 - t0
    if p0 is None or p1 is None or duration <= 0:
        return t0, t1
    distance = float(np.linalg.norm(np.subtract(p1, p0)))
    tau = np.linspace(0.0, 1.0, 2001)
    speed = distance / duration * 30 * tau ** 2 * (1 - tau) ** 2
    fast = np.nonzero(speed > MOVING_M_S)[0]
    if not len(fast):
        return t0, t0
    return t0 + tau[fast[0]] * duration, t0 + tau[fast[-1]] * duration
