"""Scores of the reaching-imitation game (stage `imitate_reach`): ground truth in, metrics out.

A round's ground truth (the layout, the script's goal, the true hand, palm and target positions
step by step, the demonstrator's timeline) is collected by the stage's `_setup_trial*` and
`_measure*` functions; here it is compared with what the robot decided and did.

Definitions:
- the demonstration runs from the demonstrator's reach onset to its arrival at its final goal
  (script times); a predictor's decision time fraction is (final decision - onset) / duration,
  its decision correct when the final decision is the script's final goal. No decision counts
  as wrong with a time fraction of 2 (the median then fails any sensible gate).
- a reach succeeds when the true palm, when the robot's reach ends, is within
  `success_tolerance_m` of the demonstrated target's pre-grasp point (`hover_m` above its
  centre).
- a round is anticipated when the robot's reach started (its own record) before the
  demonstrator's hand truly arrived at its final goal (script time).
- turn overlap: time when both the demonstrator's hand and the robot's palm truly move (faster
  than MOVING_M_S); response latency: from the demonstrator's hand back at rest (script) to the
  robot's palm starting to move.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.metrics.motion import MOVING_M_S

NO_DECISION_FRAC = 2.0
PREDICTOR_NAMES = ("nearest", "direction", "lookahead")

METRICS = ("goal_accuracy", "decision_time_frac",
           "goal_accuracy_nearest", "decision_time_frac_nearest",
           "goal_accuracy_direction", "decision_time_frac_direction",
           "goal_accuracy_lookahead", "decision_time_frac_lookahead",
           "paired_both_right", "paired_only_nearest_right", "paired_only_direction_right",
           "decision_time_gain_frac", "switch_rounds", "switch_followed_rate",
           "reach_success_rate", "reach_error_cm", "reach_start_frac", "started_before_end_rate",
           "anticipation_rate", "targets_per_round_min",
           "turn_overlap_s", "response_latency_s", "hand_track_error_cm", "blocked_reaches", "rounds",
           "images_rendered", "rest_reachable")

METRIC_HELP = {
    "goal_accuracy": "fraction of demonstrations whose final decision (acting predictor) is the "
                     "demonstrated goal",
    "decision_time_frac": "median (final decision - reach onset) / reach duration, acting "
                          "predictor (no decision: 2)",
    "goal_accuracy_*": "the same for one predictor (both run on the same tracks)",
    "decision_time_frac_*": "the same for one predictor",
    "paired_*": "demonstrations both / only one predictor got right (same demonstrations)",
    "decision_time_gain_frac": "median over demonstrations both got right of nearest's minus "
                               "direction's decision time fraction (> 0: direction earlier)",
    "switch_rounds": "demonstrations in which the hand switched goal mid-reach",
    "switch_followed_rate": "of those, the fraction where the robot's final VITE target was the "
                            "second goal",
    "reach_success_rate": "fraction of rounds whose palm ended within success_tolerance_m of the "
                          "demonstrated target's pre-grasp point",
    "reach_error_cm": "median distance of the palm from the pre-grasp point of the target the "
                      "robot chose, when its reach ended",
    "reach_start_frac": "median (robot's palm onset - reach onset) / reach duration (< 1: it "
                        "started before the demonstration ended)",
    "started_before_end_rate": "fraction of rounds where the robot started before the "
                               "demonstration ended",
    "anticipation_rate": "fraction of rounds where the robot started its reach (its own log) "
                         "before the demonstrator's hand truly arrived at its final goal",
    "targets_per_round_min": "fewest candidate targets laid out in a round",
    "turn_overlap_s": "total time both the demonstrator's hand and the robot's palm moved",
    "response_latency_s": "median time from the demonstrator's hand back at rest to the robot's "
                          "palm starting to move",
    "blocked_reaches": "reaches the robot found blocked by its own body (joints far from their "
                       "command at the end) and planned again within a learnt joint limit",
    "hand_track_error_cm": "median distance of the robot's hand track from the true hand while "
                           "the demonstrator reaches",
}


@dataclass
class RoundScript:
    """One round as the experimenter set it up (ground truth)."""

    round: int
    layout: dict[str, np.ndarray]
    goal: str
    switch_to: str
    speed_m_s: float
    lateral_curvature: float
    switch_at_frac: float
    timeline_start: int

    @property
    def final_goal(self) -> str:
        return self.switch_to or self.goal

    def message(self) -> dict:
        return {"layout": [{"name": n, "position_m": v.round(4).tolist()}
                           for n, v in self.layout.items()],
                "goal": self.goal, "switch_to": self.switch_to,
                "peak_speed_m_s": round(self.speed_m_s, 3),
                "lateral_curvature": round(self.lateral_curvature, 3),
                "switch_at_frac": round(self.switch_at_frac, 3)}


@dataclass
class Trace:
    """True positions every control step of a round (from `_measure_step`)."""

    t_s: list[float] = field(default_factory=list)
    partner_hand_m: list[np.ndarray] = field(default_factory=list)
    palm_m: list[np.ndarray] = field(default_factory=list)
    targets_m: list[dict] = field(default_factory=list)
    hand_track_m: list = field(default_factory=list)
    timeline: list[dict] = field(default_factory=list)


def _speeds(t, points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if len(p) < 2:
        return np.zeros(len(p))
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    return np.concatenate([[0.0], v])


def _event(timeline, event, after_s=-np.inf, goal=None) -> float | None:
    for e in timeline:
        if e["event"] == event and e["t_s"] >= after_s and (goal is None or e["goal"] == goal):
            return float(e["t_s"])
    return None


def score_round(script: RoundScript, trace: Trace, record, params) -> dict:
    """Every per-round score (floats or None)."""
    t = np.asarray(trace.t_s)
    onset = _event(trace.timeline, "move_start", goal=script.goal)
    arrival = _event(trace.timeline, "move_end", after_s=onset or 0.0, goal=script.final_goal)
    back = _event(trace.timeline, "move_end", after_s=(arrival or 0.0) + 1e-9, goal="")
    duration = (arrival - onset) if onset is not None and arrival is not None else None
    out: dict = {"onset_s": onset, "arrival_s": arrival, "partner_rest_s": back,
                 "targets": len(script.layout)}
    for name in PREDICTOR_NAMES:
        decisions = record.decisions.get(name, [])
        final = decisions[-1] if decisions else None
        out[f"goal_{name}"] = None if final is None else final[1]
        out[f"right_{name}"] = final is not None and final[1] == script.final_goal
        if final is None or duration is None or duration <= 0:
            out[f"frac_{name}"] = NO_DECISION_FRAC
        else:
            out[f"frac_{name}"] = (final[0] - onset) / duration
        out[f"decisions_{name}"] = [{"time_s": round(s, 3), "goal": g} for s, g in decisions]
    out["switch"] = bool(script.switch_to)
    out["arm_lag_rad"] = record.arm_lag_rad
    out["blocked"] = record.blocked
    out["vite_goals"] = [g for _, g in record.vite_targets]
    out["followed"] = bool(record.vite_targets) and record.vite_targets[-1][1] == script.final_goal
    partner_speed = _speeds(t, trace.partner_hand_m)
    palm_speed = _speeds(t, trace.palm_m)
    dt = np.diff(t, prepend=t[0]) if len(t) else np.zeros(0)
    both = (partner_speed > MOVING_M_S) & (palm_speed > MOVING_M_S)
    out["overlap_s"] = float(np.sum(dt[both]))
    moving = np.nonzero(palm_speed > MOVING_M_S)[0]
    palm_onset = float(t[moving[0]]) if len(moving) else None
    out["palm_onset_s"] = palm_onset
    out["latency_s"] = (palm_onset - back) if palm_onset is not None and back is not None else None
    out["start_frac"] = ((palm_onset - onset) / duration) if palm_onset is not None and duration \
        else None
    out["robot_start_s"] = record.reach_start_s
    out["anticipated"] = record.reach_start_s is not None and arrival is not None and \
        record.reach_start_s < arrival
    out["reach_error_m"] = out["success"] = None
    out["target_error_m"] = out["palm_to_own_target_m"] = None
    if record.reach_end_s is not None and len(t):
        i = int(np.argmin(np.abs(t - record.reach_end_s)))
        hover = np.array([0.0, 0.0, params.hover_m])
        palm = np.asarray(trace.palm_m[i])
        goal_true = trace.targets_m[i][script.final_goal] + hover
        out["success"] = bool(np.linalg.norm(palm - goal_true) <= params.success_tolerance_m)
        chosen = record.vite_targets[-1][1]
        true_goal = trace.targets_m[i][chosen] + hover
        out["reach_error_m"] = float(np.linalg.norm(palm - true_goal))
        out["target_error_m"] = float(np.linalg.norm(record.reach_target_m - true_goal))
        out["palm_to_own_target_m"] = float(np.linalg.norm(palm - record.reach_target_m))
    else:
        out["success"] = False
    track_errors = [float(np.linalg.norm(np.asarray(tr) - np.asarray(h)))
                    for s, tr, h in zip(t, trace.hand_track_m, trace.partner_hand_m)
                    if tr is not None and onset is not None and arrival is not None
                    and onset <= s <= arrival]
    out["hand_track_error_m"] = float(np.median(track_errors)) if track_errors else None
    return out


class RoundScores:
    """Per-round scores collected over an attempt, reduced to the stage's metrics."""

    def __init__(self) -> None:
        self.rounds: list[dict] = []

    def add(self, scores: dict) -> None:
        self.rounds.append(scores)

    def _rate(self, key, rounds=None) -> float:
        rounds = self.rounds if rounds is None else rounds
        return float(np.mean([bool(r[key]) for r in rounds])) if rounds else float("nan")

    def _median(self, key) -> float:
        values = [r[key] for r in self.rounds if r.get(key) is not None]
        return float(np.median(values)) if values else float("nan")

    def gate_view(self) -> dict[str, float]:
        return {"goal_accuracy_nearest": self._rate("right_nearest"),
                "goal_accuracy_direction": self._rate("right_direction")}

    def metrics(self, params) -> dict[str, float]:
        acting = params.predictor
        m: dict[str, float] = {}
        for name in PREDICTOR_NAMES:
            m[f"goal_accuracy_{name}"] = self._rate(f"right_{name}")
            m[f"decision_time_frac_{name}"] = self._median(f"frac_{name}")
        m["goal_accuracy"] = m[f"goal_accuracy_{acting}"]
        m["decision_time_frac"] = m[f"decision_time_frac_{acting}"]
        both = [r for r in self.rounds if r["right_nearest"] and r["right_direction"]]
        m["paired_both_right"] = float(len(both))
        m["paired_only_nearest_right"] = float(sum(r["right_nearest"] and not r["right_direction"]
                                                   for r in self.rounds))
        m["paired_only_direction_right"] = float(sum(r["right_direction"] and not
                                                     r["right_nearest"] for r in self.rounds))
        m["decision_time_gain_frac"] = float(np.median(
            [r["frac_nearest"] - r["frac_direction"] for r in both])) if both else float("nan")
        switches = [r for r in self.rounds if r["switch"]]
        m["switch_rounds"] = float(len(switches))
        m["switch_followed_rate"] = self._rate("followed", switches) if switches else 1.0
        m["reach_success_rate"] = self._rate("success")
        m["reach_error_cm"] = 100.0 * self._median("reach_error_m")
        m["reach_start_frac"] = self._median("start_frac")
        m["started_before_end_rate"] = float(np.mean(
            [r["start_frac"] is not None and r["start_frac"] < 1.0 for r in self.rounds]))
        m["anticipation_rate"] = self._rate("anticipated")
        m["targets_per_round_min"] = float(min(r["targets"] for r in self.rounds)) \
            if self.rounds else float("nan")
        m["turn_overlap_s"] = float(sum(r["overlap_s"] for r in self.rounds))
        m["response_latency_s"] = self._median("latency_s")
        m["hand_track_error_cm"] = 100.0 * self._median("hand_track_error_m")
        m["blocked_reaches"] = float(sum(r["blocked"] for r in self.rounds))
        m["rounds"] = float(len(self.rounds))
        return m
