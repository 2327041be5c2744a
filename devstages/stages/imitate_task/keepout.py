"""The hand's keep-out of `imitate_task` (where a neighbour must not be for the hand to get at an
object, `placement.Clearance`), with a slack the robot learns from its own placements.

The open hand is as wide as the palm (11 cm on baltazar): a neighbour's centre `side_m` (8.5
cm) beside the object leaves well under a centimetre between the open jaws and it when the
hand arrives exactly where the robot meant. It does not: the robot sees, after each place,
where the object it put down now lies against where it meant to put it (its own eyes, no
truth). The median of those misses (a robust figure: an object knocked away by something else
is not a miss of the hand) widens the keep-out beside, ahead of and behind the object (the
jaws and the palm) by that much; before it has seen `slack_after` places it uses the prior.
The plans try the roomiest rules first (`rule_sets`): the slack with each trail, then without
it, so a crowded key point still gets a plan."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from devstages.imitation.placement import Clearance, PlanRules
from devstages.stages.imitate_task.region import NODE_M

SLACK_AFTER = 3  # own placements seen before the learned slack replaces the prior


class KeepOut:
    """Mixed into ImitateTaskStage (uses self.params, self._nodes)."""

    def _init_keep_out(self) -> None:
        p = self.params
        self.own_misses_m: list[float] = []
        self.plain_rules = PlanRules(margin_m=0.03, band_m=p.band_m,
                                     min_distance_m=p.min_distance_m,
                                     kinds=tuple(p.relation_kinds))
        self._yaw_nodes = tuple((i * NODE_M, j * NODE_M, yaw)
                                for (i, j), (_, yaw) in self._nodes.items())
        self._build_rule_sets()

    def keep_out_slack_m(self) -> float:
        """The slack the robot's own placement misses call for (prior until it has seen a few)."""
        prior, most = self.params.keep_out_slack_m
        if len(self.own_misses_m) < SLACK_AFTER:
            return float(prior)
        return float(np.clip(np.median(self.own_misses_m), 0.0, most))

    def _build_rule_sets(self) -> None:
        """From the most room for the hand to the least: for each trail (the wrist's way in
        behind the object, then half of it, then none) the keep-out with the learned slack,
        then without; a plan (and the experimenter's layout) takes the first set that has one."""
        p = self.params
        plain = self.plain_rules
        self.rule_sets = [plain]
        if p.hand_clearance:
            side, ahead, behind, trail, trail_side = p.keep_out_m
            slack = self.keep_out_slack_m()
            trails = (trail, 0.5 * (trail + behind), behind) if trail > behind else (behind,)
            sets = []
            for length in trails:
                for extra in ((slack, 0.0) if slack > 0.0 else (0.0,)):
                    sets.append(replace(plain, clearance=Clearance(
                        side + extra, ahead + extra, behind + extra, max(length, behind + extra),
                        trail_side, yaw_nodes=self._yaw_nodes)))
            self.rule_sets = sets
        self.rules = self.rule_sets[0]

    def _own_misses(self, placed: dict, seen: dict, believed) -> list[float]:
        """Where the robot sees each object it put down (name -> where it meant to put it)
        against that; remembered, and the keep-out rebuilt with the new slack."""
        misses = [float(np.linalg.norm(believed(seen[name])[:2] - np.asarray(goal, float)[:2]))
                  for name, goal in placed.items() if name in seen]
        if misses:
            self.own_misses_m.extend(misses)
            self._build_rule_sets()
        return misses
