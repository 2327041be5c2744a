"""Scoring of stage `imitate_task` against the demonstration (ground truth: read only in
`score*` / `measure*`) and its metrics.

The demonstration's truth (`demo_truth`: the true task states observe_task recorded) says what
the robot must reproduce, never its own description or plan. A true step is attempted when the
robot's description has key points in its two states (`demo_truth.align_key_points`); the
robot's step between them is scored on the robot's true layout before and after it:
- absolute (no ordering changed, D5.2 section 4.3): the demonstrated object's counterpart (the
  same object, on the robot's side) truly moved by the true demonstrated displacement carried
  into the robot's frame (`demo_truth.demonstrated_displacement`), within `absolute_tolerance_m`,
  and no other object moved farther than that;
- relational: every relation the demonstrator truly produced (the true state's stated slots of
  `relation_kinds`, from its true viewpoint) holds among the robot's true object positions.
Turn overlap and latency come from the demonstrator's timeline."""

from __future__ import annotations

import numpy as np

from devstages.imitation.demo_truth import (align_key_points, demonstrated_displacement,
                                            true_slots)
from devstages.imitation.placement import reproduced, stated
from devstages.imitation.task_description import ABSOLUTE
from devstages.metrics.motion import MOVING_M_S

TRUTH_SLOT_BAND_M = 0.0  # truth scoring: the relation as it truly is, no band
ALIGN_TOLERANCE_FRAMES = 3  # a key frame this near a true state's stretch is of that state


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

    def measure_scene(self, world, names) -> dict:
        """True (x, y) of the task's objects by their scene names (what the truth compares)."""
        return {n: world.truth.object_position(n)[:2].copy() for n in names}

    def score_layout(self, world, scene, wanted) -> dict:
        """The robot's layout against its own description's wanted relations (agreement)."""
        true_xy = self.measure_positions(world, scene)
        right, judged = reproduced(true_xy, stated(wanted), tuple(self.params.relation_kinds), 0.03,
                                   TRUTH_SLOT_BAND_M)
        return {"ok": bool(right == judged), "right": right, "judged": judged,
                "true_xy": {n: v.tolist() for n, v in true_xy.items()}}

    def scored_demonstrations(self, td) -> list[int]:
        """The demonstrations of the task description `td` that can be scored: those whose
        truth has a step (a description without its truth cannot be scored at all)."""
        states = [truth["states"] for truth in td.truth]
        if len(states) != len(td.demonstrations):
            raise ValueError("the task description carries no truth of its demonstrations "
                             "(what the demonstrator truly did): imitation cannot be scored "
                             "against it")
        return [i for i, s in enumerate(states) if len(s) >= 2]

    def score_initial(self, world, td, i: int, names) -> dict:
        """The set-up layout against the demonstration's true first state."""
        xy = self.measure_scene(world, names)
        right, judged = self._score_relations(xy, td.truth[i], 0)
        return {"ok": bool(right == judged), "right": right, "judged": judged}

    def _score_relations(self, xy: dict, truth: dict, j: int) -> tuple[int, int]:
        """(right, judged): the relations the demonstrator truly produced at state j (stated
        ones of `relation_kinds`) among the robot's true positions `xy` (scene names)."""
        wanted = {k: v for k, v in stated(true_slots(truth, j)).items()
                  if set(k[1:]) <= set(xy)}
        return reproduced(xy, wanted, tuple(self.params.relation_kinds), 0.03, TRUTH_SLOT_BAND_M)

    def score_demonstration(self, td, i: int, key_points: list, steps: list[dict],
                            final_xy: dict | None) -> dict:
        """The task (demonstration `i` of the task description `td`) scored against what the
        demonstrator truly did: one record per true step (`steps`: the robot's, each with the
        true layout before and after it, `true_before_m` / `true_after_m`), and the final
        layout against the true final relations."""
        truth = td.truth[i]
        match = align_key_points(truth, key_points, ALIGN_TOLERANCE_FRAMES)
        by_state = {j: k for k, j in match.items()}
        out = []
        for j in range(1, len(truth["states"])):
            k = by_state.get(j)
            attempt = steps[k - 1] if k is not None and 1 <= k <= len(steps) \
                and match.get(k - 1) == j - 1 else None
            out.append(self._score_true_step(truth, j, attempt))
        right = judged = 0
        if final_xy is not None:
            right, judged = self._score_relations(final_xy, truth, len(truth["states"]) - 1)
        return {"true_steps": out, "final_right": right, "final_judged": judged}

    def _score_true_step(self, truth: dict, j: int, attempt: dict | None) -> dict:
        state = truth["states"][j]
        rec = {"state": j, "kind": state["step"], "moved": list(state["moved"]),
               "attempted": attempt is not None and bool(attempt.get("planned")), "ok": False}
        if attempt is None:
            return rec
        rec["robot_step"] = attempt["index"]
        before = {n: np.asarray(v, float) for n, v in attempt["true_before_m"].items()}
        after = {n: np.asarray(v, float) for n, v in attempt["true_after_m"].items()}
        if state["step"] != ABSOLUTE:
            right, judged = self._score_relations(after, truth, j)
            rec.update(ok=bool(right == judged), right=right, judged=judged)
            return rec
        tol = self.params.absolute_tolerance_m
        errors, others = [], []
        for name in before:
            moved = after[name] - before[name]
            if name in state["moved"]:
                errors.append(float(np.linalg.norm(
                    moved - demonstrated_displacement(truth, j, name))))
            else:
                others.append(float(np.linalg.norm(moved)))
        if len(errors) != len(state["moved"]):
            return rec  # the demonstrated object has no counterpart on the robot's side
        rec["error_m"] = float(max(errors)) if errors else 0.0
        rec["others_moved_m"] = float(max(others)) if others else 0.0
        rec["ok"] = bool(rec["error_m"] <= tol and rec["others_moved_m"] <= tol)
        return rec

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
        """The robot's step against its own description (agreement, not success): its wanted
        relations among the true positions; an absolute step's planned move (how far the plan
        had to shift from the described displacement); the true layout by scene name."""
        true_xy = self.measure_positions(world, scene)
        kinds = tuple(self.params.relation_kinds)
        right, judged = reproduced(true_xy, stated(wanted), kinds, 0.03, TRUTH_SLOT_BAND_M)
        e_right, e_judged = reproduced(true_xy, wanted, kinds, 0.03, TRUTH_SLOT_BAND_M)
        d_right, d_judged = reproduced(true_xy, wanted, ("depth",), 0.03, TRUTH_SLOT_BAND_M)
        out = {"own_ok": bool(right == judged), "right": right, "judged": judged,
               "exact": bool(e_right == e_judged),
               "depth_right": d_right, "depth_judged": d_judged,
               "true_xy": {n: v.tolist() for n, v in true_xy.items()},
               "true_after_m": {o: self.measure_scene(world, [o])[o].tolist()
                                for o in before_true}}
        if point["step"] == "absolute" and targets_own and preferred:
            shifts = [float(np.linalg.norm(np.asarray(target) - preferred[n]))
                      for n, target in targets_own.items() if n in preferred]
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
        true_steps = [s for t in tasks for s in t["true_steps"]]
        picks = [k for s in steps for k in s["picks"]]
        scored = [s for s in steps if s.get("ok") is not None]  # attempting a true step

        def rate(items, key="ok"):
            return float(np.mean([bool(i.get(key, False)) for i in items])) if items else nan

        absolute = [s for s in true_steps if s["kind"] == ABSOLUTE]
        relational = [s for s in true_steps if s["kind"] != ABSOLUTE]
        errors = [s["error_m"] for s in absolute if "error_m" in s]
        shifts = [s["absolute_shift_m"] for s in steps if "absolute_shift_m" in s]
        d_judged = sum(s["depth_judged"] for s in steps)
        latencies = [t["latency_s"] for t in tasks if t.get("latency_s") is not None]
        final_judged = sum(t["final_judged"] for t in tasks)
        return {
            "task_success_rate": rate(tasks, "success"),
            "step_success_rate": rate(true_steps),
            "absolute_step_error_cm": 100 * float(np.median(errors)) if errors else nan,
            "relational_step_success_rate": rate(relational),
            "absolute_step_success_rate": rate(absolute),
            "end_to_end_relation_accuracy": float(sum(t["final_right"] for t in tasks)
                                                  / final_judged) if final_judged else nan,
            "steps_not_attempted": float(sum(not s["attempted"] for s in true_steps)),
            "own_description_agreement": rate(steps, "own_ok"),
            "exact_step_success_rate": rate(steps, "exact"),
            "initial_point_rate": float(np.mean([t["initial"]["ok"] for t in tasks])),
            "self_check_agreement": float(np.mean([s["self_check"] == s["ok"] for s in scored]))
            if scored else nan,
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
            "steps": float(len(true_steps)),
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
