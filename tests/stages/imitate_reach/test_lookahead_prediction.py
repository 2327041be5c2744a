"""The lookahead predictor on synthetic minimum-jerk reaches among three targets 8 cm apart: it
names the goal of a reach before the hand arrives and before D5.2's nearest-target rule does,
decides nothing without a clear winner, and a changed mind wins the second goal."""

import math

import numpy as np
import pytest

from devstages.perception.goal_prediction import LookaheadPredictor, NearestTargetPredictor
from devstages.sim.demonstrator import min_jerk

DT = 0.05
REST = np.array([0.62, 0.0, 0.72])
HOVER = np.array([0.0, 0.0, 0.08])
TARGETS = {"a": np.array([0.35, -0.19, 0.66]), "b": np.array([0.33, -0.11, 0.66]),
           "c": np.array([0.36, -0.03, 0.66])}


def _path(goal, lateral, duration_s=1.0, switch_to=None, switch_at=0.4, noise_m=0.0, seed=0):
    """The demonstrator's reach: minimum jerk to 8 cm above the goal, bowed sideways by
    `lateral` of its length (sin profile), a second movement superimposed on a switch."""
    rng = np.random.default_rng(seed)
    end = TARGETS[goal] + HOVER
    chord = end - REST
    side = np.array([-chord[1], chord[0], 0.0])
    side /= np.linalg.norm(side)
    t = np.arange(0.0, duration_s * (1.8 if switch_to else 1.0) + 0.3, DT)
    points = []
    for ti in t:
        s = min_jerk(ti / duration_s)
        p = REST + s * chord + lateral * np.linalg.norm(chord) * math.sin(math.pi * s) * side
        if switch_to:
            p = p + min_jerk((ti - switch_at * duration_s) / (0.8 * duration_s)) * (
                TARGETS[switch_to] - TARGETS[goal])
        points.append(p + rng.normal(0.0, noise_m, 3))
    points = np.array(points)
    return t, points, np.gradient(points, DT, axis=0)


def _final(predictor, t, points, velocity):
    for ti, p, v in zip(t, points, velocity):
        predictor.update(ti, p, v, TARGETS)
    return predictor.final_decision


@pytest.mark.parametrize("goal", ["a", "b", "c"])
def test_the_goal_of_a_reach_is_named_before_the_hand_arrives_and_before_the_nearest_rule(goal):
    t, points, velocity = _path(goal, 0.0, noise_m=0.001, seed=ord(goal))
    lookahead = LookaheadPredictor()
    final = _final(lookahead, t, points, velocity)
    assert final is not None and final[1] == goal and lookahead.decisions[0][0] < 1.0
    nearest = NearestTargetPredictor(threshold_m=0.15)
    _final(nearest, t, points, velocity)
    assert lookahead.decisions[0][0] < nearest.decisions[0][0]


def test_a_changed_mind_wins_the_second_goal():
    t, points, velocity = _path("a", 0.0, switch_to="c", switch_at=0.45)
    final = _final(LookaheadPredictor(), t, points, velocity)
    assert final is not None and final[1] == "c"


def test_no_clear_winner_no_decision():
    """A straight reach to the point halfway between two targets 12 cm apart: the extrapolated
    hand is as near one as the other, and it ends over neither."""
    global TARGETS
    saved = dict(TARGETS)
    try:
        TARGETS.clear()
        TARGETS.update({"a": np.array([0.34, -0.06, 0.66]), "b": np.array([0.34, 0.06, 0.66]),
                        "mid": np.array([0.34, 0.0, 0.66])})
        t, points, velocity = _path("mid", 0.0)
        del TARGETS["mid"]
        assert _final(LookaheadPredictor(), t, points, velocity) is None
    finally:
        TARGETS.clear()
        TARGETS.update(saved)


def test_a_hand_that_never_moves_decides_nothing():
    t = np.arange(0.0, 1.0, DT)
    points = np.repeat(REST[None, :], len(t), axis=0)
    assert _final(LookaheadPredictor(), t, points, np.zeros_like(points)) is None
