"""What `imitate_task` reproduces at a key point and where its objects go: the wanted slots of
the description's viewer, the demonstrated displacement carried into the robot's frame, the
plan (the roomiest rule set that has one; `placement.plan_step`, else `plan_all`), and the
robot's own check of a step (its eyes: the stated relations, and an absolute step's move)."""

from __future__ import annotations

import numpy as np

from devstages.imitation.placement import (Region, plan_all, plan_step, reproduced,
                                           robot_displacement, sample_moves, target_slots)
from devstages.imitation.relations import Viewer
from devstages.imitation.clearance import _clear_xy
from devstages.imitation.slots import _checks, _holds_xy, stated

ROOM_SAMPLES = 120  # new layouts of every object drawn in search of one that leaves the room


class StepPlanner:
    """Plans a key point on the robot's `region` (a `placement.Region`) with the rule sets of
    its `keep_out` (`KeepOut`: they change as the robot learns its slack)."""

    def __init__(self, params, region: Region, keep_out) -> None:
        self.params, self.region, self.keep_out = params, region, keep_out

    # ---- what to reproduce ---------------------------------------------------------------------
    def wanted(self, demo: dict, k: int) -> dict:
        names = [d["name"] for d in demo["objects"]]
        return target_slots(demo["task_points"][k]["relations"][self.params.viewpoint], names)

    def viewer(self, demo: dict) -> Viewer:
        return Viewer(self.params.viewpoint, float(demo["viewers"][self.params.viewpoint]))

    def step_kind(self, demo: dict, k: int) -> str:
        """How the robot reproduces key point k: as described, except that a step of one
        mover that left every stated relation of `relation_kinds` as it was is absolute (D5.2:
        "there is no difference in the ordering of objects": in the relations it reproduces
        nothing changed, only the displacement is left to mimic; a description judges
        "relational" on a depth order or a pair at the margin as well)."""
        point = demo["task_points"][k]
        if point["step"] != "relational" or k == 0 or len(point["moved"]) != 1:
            return point["step"]
        kinds = tuple(self.params.relation_kinds)

        def relations(j):
            return {key: v for key, v in stated(self.wanted(demo, j)).items() if key[0] in kinds}
        return "absolute" if relations(k) == relations(k - 1) else point["step"]

    def next_absolute(self, demo, k) -> tuple | None:
        """(mover, displacement in the robot's frame, the relations key point k+1 states) when
        key point k+1 is an absolute step of one object, else None."""
        points = demo["task_points"]
        if k + 1 >= len(points) or self.step_kind(demo, k + 1) != "absolute" \
                or len(points[k + 1]["moved"]) != 1:
            return None
        m = points[k + 1]["moved"][0]
        before, after = points[k]["positions_m"], points[k + 1]["positions_m"]
        if m not in before or m not in after:
            return None
        delta = np.subtract(after[m][:2], before[m][:2])
        return m, robot_displacement(delta, self.viewer(demo)), stated(self.wanted(demo, k + 1))

    def preferred(self, demo, k, own_xy) -> dict:
        """Where the moved objects would go if the demonstrated displacement carried over."""
        before, after = demo["task_points"][k - 1], demo["task_points"][k]
        out = {}
        for m in after["moved"]:
            if m in own_xy and m in before["positions_m"] and m in after["positions_m"]:
                delta = np.subtract(after["positions_m"][m][:2], before["positions_m"][m][:2])
                out[m] = own_xy[m] + robot_displacement(delta, self.viewer(demo))
        return out

    def plan(self, own_xy, wanted, required, preferred, movers, rng,
             fixed: tuple[str, ...] = (), room: tuple | None = None) -> dict | None:
        """Where the objects go: the roomiest rule set that has a plan; in each, the wanted
        slots (side-by-side pairs too), else only the stated relations; then, with move_all,
        every object to a new place. `fixed`: objects the hand failed to pick where they are
        (a repair moves the others); `rng` draws plan_all's order; `room` (name, displacement):
        the next step is that object's absolute move, so plans that leave room for it come
        first (`room_for`)."""
        rule_sets = self.keep_out.rule_sets
        if movers and set(own_xy) - set(movers) <= set(fixed):
            return self.plan_displacement(own_xy, required, preferred, movers, fixed)
        tests = (self.room_for(*room), None) if room is not None and room[0] in own_xy \
            else (None,)
        for also in tests:
            for rules in rule_sets:
                for slots in (wanted, required):
                    plan = plan_step(own_xy, slots, preferred, movers, self.region, rules,
                                     fixed=fixed, also=also)
                    if plan is not None:
                        return plan
            if also is not None and self.params.move_all and not fixed:
                # no one or two moves leave the room: a new place for every object that does,
                # the next mover drawn only where its move would land on the region
                starts = {room[0]: self.room_starts(room[1])}
                for rules in (rule_sets[0], rule_sets[-1]):
                    plan = plan_all(own_xy, required, self.region, rules, rng,
                                    samples=ROOM_SAMPLES, also=also, cells_for=starts)
                    if plan is None:
                        plan = sample_moves(rng, own_xy, required, self.region, rules,
                                            tries=ROOM_SAMPLES, cells_for=starts, also=also)
                    if plan is not None:
                        return plan
        if self.params.move_all and not fixed:
            for rules in (rule_sets[0], rule_sets[-1]):
                plan = plan_all(own_xy, required, self.region, rules, rng,
                                park=self.params.park)
                if plan is not None:
                    return plan
        return None

    def room_starts(self, displacement_m) -> np.ndarray:
        """The region's cells from which a move by `displacement_m` lands on the region."""
        cells = self.region.grid()
        ends = cells + np.asarray(displacement_m, float)[:2]
        reach = 0.75 * self.params.grid_m * np.sqrt(2.0)
        near = np.min(np.sum((ends[:, None, :] - cells[None, :, :]) ** 2, axis=2), axis=1)
        return cells[near <= reach ** 2]

    def room_for(self, name: str, displacement_m, required_next: dict | None = None):
        """A test of a layout (name -> (x, y)): `name` moved by `displacement_m` would land on a
        cell of the region, clear of the others by the tightest keep-out a plan of the next
        step may use (it moves only `name`: its plan needs that much) and `min_distance_m`,
        and (given them) the next key point's stated relations would hold clearly there
        (band_m: as its plan needs)."""
        cells = self.region.grid()
        d = np.asarray(displacement_m, float)[:2]
        reach = 0.75 * self.params.grid_m * np.sqrt(2.0)
        checks = _checks(required_next, tuple(self.params.relation_kinds)) \
            if required_next is not None else []
        tightest = self.keep_out.rule_sets[-1]

        def test(xy) -> bool:
            end = np.asarray(xy[name], float) + d
            if np.min(np.sum((cells - end) ** 2, axis=1)) > reach ** 2:
                return False
            if not all(np.hypot(end[0] - q[0], end[1] - q[1]) >= self.params.min_distance_m
                       for n, q in xy.items() if n != name):
                return False
            after = {n: (float(q[0]), float(q[1])) for n, q in xy.items()}
            after[name] = (float(end[0]), float(end[1]))
            return _clear_xy(after, tightest, [name]) and \
                _holds_xy(after, checks, 0.03, self.params.band_m)
        return test

    def plan_displacement(self, own_xy, required, preferred, movers, fixed) -> dict | None:
        """An absolute step (only the movers move): the roomiest rule set whose plan puts them
        within `absolute_check_m` of the demonstrated displacement, else the plan nearest to
        it under any rule set (the hand's keep-out must not cost the displacement)."""
        best, best_cost = None, np.inf
        for rules in self.keep_out.rule_sets:
            plan = plan_step(own_xy, required, preferred, movers, self.region, rules, fixed=fixed)
            if plan is None:
                continue
            cost = max(float(np.linalg.norm(np.subtract(plan[m], preferred.get(m, own_xy[m]))))
                       for m in plan)
            if cost <= self.params.absolute_check_m:
                return plan
            if cost < best_cost - 1e-9:
                best, best_cost = plan, cost
        return best

    def sees_done(self, own_xy, required, point, targets, carried=None) -> bool:
        """The robot's own check of a key point (its eyes): the stated relations hold, and for
        an absolute step every moved object lies within absolute_check_m of where the plan put
        it and, when `carried` (what the hand felt it held and put down) is given, was carried
        there: a pick that failed left it where it was, and a planned move of 2-3 cm is within
        the eyes' error of there (the eyes alone can judge a failed pick done)."""
        right, judged = reproduced(own_xy, required, tuple(self.params.relation_kinds), 0.03)
        if right != judged:
            return False
        if point["step"] != "absolute":
            return True
        if not targets:
            return False
        movers = [m for m in point["moved"] if m in targets and m in own_xy]
        if carried is not None and not all(m in carried for m in movers):
            return False
        return all(np.linalg.norm(np.subtract(own_xy[m], targets[m])) <=
                   self.params.absolute_check_m for m in movers)
