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

SLACK_AFTER = 3  # own placements seen before the learned slack replaces the prior


class KeepOut:
    """The planning rules, roomiest first (`rule_sets`), and the slack the robot learns for
    them; `yaw_nodes`: (x_m, y_m, approach yaw_rad) over the region (`ReachableRegion`)."""

    def __init__(self, params, yaw_nodes: tuple) -> None:
        self.params = params
        self.yaw_nodes = tuple(yaw_nodes)
        self.own_misses_m: list[float] = []
        self.plain_rules = PlanRules(margin_m=0.03, band_m=params.band_m,
                                     min_distance_m=params.min_distance_m,
                                     kinds=tuple(params.relation_kinds))
        self._build_rule_sets()

    def slack_m(self) -> float:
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
            slack = self.slack_m()
            trails = (trail, 0.5 * (trail + behind), behind) if trail > behind else (behind,)
            sets = []
            for length in trails:
                for extra in ((slack, 0.0) if slack > 0.0 else (0.0,)):
                    sets.append(replace(plain, clearance=Clearance(
                        side + extra, ahead + extra, behind + extra, max(length, behind + extra),
                        trail_side, yaw_nodes=self.yaw_nodes)))
            self.rule_sets = sets

    def own_misses(self, placed: dict, seen: dict, believed) -> list[float]:
        """Where the robot sees each object it put down (name -> where it meant to put it)
        against that; remembered, and the keep-out rebuilt with the new slack."""
        misses = [float(np.linalg.norm(believed(seen[name])[:2] - np.asarray(goal, float)[:2]))
                  for name, goal in placed.items() if name in seen]
        if misses:
            self.own_misses_m.extend(misses)
            self._build_rule_sets()
        return misses

    def in_way(self, where_m, palm_m, others_m: dict) -> list[str]:
        """The neighbours the robot believes inside the object's smallest keep-out (what the
        open hand sweeps on its way in), nearest the palm first."""
        clearance = self.rule_sets[-1].clearance
        at = (float(where_m[0]), float(where_m[1]))
        near = []
        for name, o in others_m.items():
            o = np.asarray(o, float)
            inside = clearance.blocks(at, (float(o[0]), float(o[1]))) if clearance is not None \
                else np.linalg.norm(o[:2] - where_m[:2]) < self.params.min_distance_m
            if inside:
                near.append((float(np.linalg.norm(o[:2] - palm_m[:2])), name))
        return [name for _, name in sorted(near)]
