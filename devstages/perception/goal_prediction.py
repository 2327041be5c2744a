"""Predicting the goal of a demonstrator's reach from the tracked hand and targets (D5.2
section 2.6).

Two predictors with one interface, so a stage can run both on the same tracks (a paired
comparison) and let one of them act:

- `NearestTargetPredictor`, D5.2's: "the simplest and most robust being choosing, after the
  movement is well engaged, the target closest to the hand of the demonstrator ... If the
  distance from the hand to the closest target is below a given threshold, the robot reaches for
  this target." Engaged = the hand has moved `engage_m` from where its movement started.
- `DirectionPredictor`, a Bayesian goal posterior from the hand's direction of motion: each
  frame, a von Mises likelihood of the hand's horizontal velocity direction given each target
  (the direction from the hand to it), weighted by how fast the hand moves; evidence decays with
  time constant `memory_s`, so a hand that turns to another target wins that target back (a goal
  switch). It decides when one target's posterior passes `decide_probability`.

- `LookaheadPredictor`, D5.2's rule on where the hand is going rather than where it is: the
  hand's horizontal position extrapolated `lookahead_s` along its velocity; the nearest target
  is chosen once it lies within `threshold_m` of that point and `margin_m` nearer than the next.
  A hand that slows down over another target (within `over_m`, a changed mind) wins that
  target.

All switch their decision when the evidence says so (a demonstrator who changes its mind), and
record every decision with its time: the *final* decision is the one that counts.
Pure numpy: positions in any common frame (the robot's own estimate of the world frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PREDICTORS = ("nearest", "direction", "lookahead")


@dataclass
class GoalEstimate:
    goal: str | None  # the current decision (None: undecided)
    engaged: bool  # the movement is well engaged
    scores: dict[str, float]  # per target: distance (m) for nearest, posterior for direction


@dataclass
class _Base:
    engage_m: float = 0.05
    decisions: list[tuple[float, str]] = field(default_factory=list)
    goal: str | None = None
    start_m: np.ndarray | None = None
    engaged: bool = False

    def reset(self) -> None:
        self.decisions = []
        self.goal = None
        self.start_m = None
        self.engaged = False

    def _engage(self, hand_m: np.ndarray) -> None:
        if self.start_m is None:
            self.start_m = np.array(hand_m, dtype=float)
        self.engaged = self.engaged or float(np.linalg.norm(hand_m - self.start_m)) > self.engage_m

    def _decide(self, t_s: float, goal: str) -> None:
        if goal != self.goal:
            self.goal = goal
            self.decisions.append((float(t_s), goal))

    @property
    def final_decision(self) -> tuple[float, str] | None:
        return self.decisions[-1] if self.decisions else None


@dataclass
class NearestTargetPredictor(_Base):
    """D5.2 section 2.6: once engaged, the closest target, when it is nearer than `threshold_m`."""

    threshold_m: float = 0.15
    name: str = "nearest"

    def update(self, t_s: float, hand_m, hand_velocity_m_s, targets: dict) -> GoalEstimate:
        hand = np.asarray(hand_m, dtype=float)
        self._engage(hand)
        distances = {n: float(np.linalg.norm(hand - np.asarray(p, float)))
                     for n, p in targets.items()}
        if self.engaged and distances:
            closest = min(distances, key=distances.get)
            if distances[closest] < self.threshold_m:
                self._decide(t_s, closest)
        return GoalEstimate(self.goal, self.engaged, distances)


@dataclass
class DirectionPredictor(_Base):
    """Goal posterior from the direction of the hand's horizontal motion (von Mises evidence)."""

    concentration: float = 8.0  # kappa of the von Mises likelihood (about 20 deg spread)
    reference_speed_m_s: float = 0.15  # evidence weight min(speed / this, 1)
    min_speed_m_s: float = 0.08  # slower: the direction is tracking noise, no evidence
    over_m: float = 0.05  # horizontally this close, the hand is over the target
    memory_s: float = 0.3  # evidence decay time constant
    decide_probability: float = 0.9
    name: str = "direction"
    log_evidence: dict[str, float] = field(default_factory=dict)
    _last_t_s: float | None = None

    def reset(self) -> None:
        super().reset()
        self.log_evidence = {}
        self._last_t_s = None

    def posterior(self) -> dict[str, float]:
        if not self.log_evidence:
            return {}
        names = list(self.log_evidence)
        values = np.array([self.log_evidence[n] for n in names])
        p = np.exp(values - values.max())
        p /= p.sum()
        return dict(zip(names, p.tolist()))

    def update(self, t_s: float, hand_m, hand_velocity_m_s, targets: dict) -> GoalEstimate:
        hand = np.asarray(hand_m, dtype=float)
        velocity = np.asarray(hand_velocity_m_s, dtype=float)
        self._engage(hand)
        dt = 0.0 if self._last_t_s is None else max(float(t_s) - self._last_t_s, 0.0)
        self._last_t_s = float(t_s)
        decay = math.exp(-dt / self.memory_s) if self.memory_s > 0 else 1.0
        self.log_evidence = {n: decay * self.log_evidence.get(n, 0.0) for n in targets}
        planar = velocity[:2]
        speed = float(np.linalg.norm(planar))
        if speed > self.min_speed_m_s:
            weight = min(speed / self.reference_speed_m_s, 1.0)
            heading = planar / speed
            for n, p in targets.items():
                to_target = np.asarray(p, float)[:2] - hand[:2]
                distance = float(np.linalg.norm(to_target))
                # over a target its direction is undefined: the hand is where it was going
                cos = float(heading @ to_target) / distance if distance > self.over_m else 1.0
                self.log_evidence[n] += weight * self.concentration * cos
        post = self.posterior()
        if self.engaged and post:
            best = max(post, key=post.get)
            if post[best] >= self.decide_probability:
                self._decide(t_s, best)
        return GoalEstimate(self.goal, self.engaged, post)


@dataclass
class LookaheadPredictor(_Base):
    """D5.2's nearest-target rule applied to where the hand is going: its position extrapolated
    `lookahead_s` along its velocity, horizontally; a clear winner only, and the target the hand
    slows down over has the last word."""

    lookahead_s: float = 0.3
    threshold_m: float = 0.15  # the extrapolated hand this close (horizontally) to the target
    margin_m: float = 0.02  # ... and this much closer to it than to the next one
    over_m: float = 0.05  # horizontally this close and slowing down, the hand is over a target
    name: str = "lookahead"
    _peak_m_s: float = 0.0

    def reset(self) -> None:
        super().reset()
        self._peak_m_s = 0.0

    def update(self, t_s: float, hand_m, hand_velocity_m_s, targets: dict) -> GoalEstimate:
        hand = np.asarray(hand_m, dtype=float)
        velocity = np.asarray(hand_velocity_m_s, dtype=float)[:2]
        speed = float(np.linalg.norm(velocity))
        self._peak_m_s = max(self._peak_m_s, speed)
        self._engage(hand)
        ahead = hand[:2] + self.lookahead_s * velocity
        distances = {n: float(np.linalg.norm(ahead - np.asarray(p, float)[:2]))
                     for n, p in targets.items()}
        if not self.engaged or not targets:
            return GoalEstimate(self.goal, self.engaged, distances)
        over = {n: float(np.linalg.norm(hand[:2] - np.asarray(p, float)[:2]))
                for n, p in targets.items()}
        closest = min(over, key=over.get)
        ranked = sorted(distances, key=distances.get)
        clear = len(ranked) == 1 or distances[ranked[1]] - distances[ranked[0]] > self.margin_m
        if over[closest] < self.over_m and speed < 0.5 * self._peak_m_s:
            self._decide(t_s, closest)  # a changed mind: the hand came to this one
        elif self.goal is None and distances[ranked[0]] < self.threshold_m and clear:
            self._decide(t_s, ranked[0])
        return GoalEstimate(self.goal, self.engaged, distances)


def make_predictor(name: str, *, threshold_m: float, engage_m: float, **direction):
    """A predictor by name ('nearest': D5.2's, 'direction': the posterior)."""
    if name == "nearest":
        return NearestTargetPredictor(engage_m=engage_m, threshold_m=threshold_m)
    if name == "direction":
        return DirectionPredictor(engage_m=engage_m, **direction)
    if name == "lookahead":
        return LookaheadPredictor(engage_m=engage_m, threshold_m=threshold_m)
    raise ValueError(f"unknown goal predictor {name!r}; choose one of {PREDICTORS}")
