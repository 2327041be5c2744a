"""Goal predictors on synthetic hand paths: the seed's nearest-target rule and the direction
posterior pick the demonstrated goal, the posterior decides earlier, both follow a switch."""

import numpy as np
import pytest

from devstages.perception.goal_prediction import (DirectionPredictor, NearestTargetPredictor,
                                                  make_predictor)
from devstages.sim.demonstrator import min_jerk

DT = 0.05
REST = np.array([0.62, 0.0, 0.72])
TARGETS = {"a": np.array([0.33, -0.15, 0.66]), "b": np.array([0.33, 0.0, 0.66]),
           "c": np.array([0.30, 0.12, 0.66])}
HOVER = np.array([0.0, 0.0, 0.08])


def _path(goal, duration_s=1.2, switch_to=None, switch_at=0.4, noise_m=0.0, seed=0):
    """Minimum-jerk reach to `goal` (8 cm above it); a switch superimposes a second one."""
    rng = np.random.default_rng(seed)
    end1 = TARGETS[goal] + HOVER
    total = duration_s + (duration_s if switch_to else 0.0) * 0.8
    t = np.arange(0.0, total + 0.3, DT)
    points = []
    for ti in t:
        p = REST + min_jerk(ti / duration_s) * (end1 - REST)
        if switch_to:
            p = p + min_jerk((ti - switch_at * duration_s) / (0.8 * duration_s)) * (
                TARGETS[switch_to] - TARGETS[goal])
        points.append(p + rng.normal(0.0, noise_m, 3))
    points = np.array(points)
    velocity = np.gradient(points, DT, axis=0)
    return t, points, velocity


def _run(predictor, t, points, velocity):
    for ti, p, v in zip(t, points, velocity):
        predictor.update(ti, p, v, TARGETS)
    return predictor


@pytest.mark.parametrize("goal", ["a", "b", "c"])
def test_both_predictors_pick_the_goal_of_a_straight_reach(goal):
    t, points, velocity = _path(goal, noise_m=0.003)
    nearest = _run(NearestTargetPredictor(threshold_m=0.15), t, points, velocity)
    direction = _run(DirectionPredictor(), t, points, velocity)
    assert nearest.final_decision[1] == goal
    assert direction.final_decision[1] == goal
    duration = 1.2
    assert 0.0 < nearest.final_decision[0] / duration < 1.0  # before the reach ends
    assert direction.final_decision[0] < nearest.final_decision[0]  # and the posterior earlier


def test_nearest_waits_for_the_threshold_and_engagement():
    t, points, velocity = _path("b")
    tight = _run(NearestTargetPredictor(threshold_m=0.05), t, points, velocity)
    assert tight.final_decision is None  # the hand stops 8 cm above: never within 5 cm
    p = NearestTargetPredictor(threshold_m=0.5, engage_m=0.05)
    estimate = p.update(0.0, REST, np.zeros(3), TARGETS)
    assert estimate.goal is None and not estimate.engaged  # not moved yet: no decision


def test_a_switch_of_goal_is_followed_by_both():
    t, points, velocity = _path("a", switch_to="c", switch_at=0.45)
    nearest = _run(NearestTargetPredictor(threshold_m=0.15), t, points, velocity)
    direction = _run(DirectionPredictor(), t, points, velocity)
    assert nearest.final_decision[1] == "c"
    assert [g for _, g in direction.decisions][-1] == "c"
    assert direction.decisions[0][1] == "a"  # it first believed the first goal


def test_make_predictor_names():
    assert isinstance(make_predictor("nearest", threshold_m=0.1, engage_m=0.05),
                      NearestTargetPredictor)
    assert isinstance(make_predictor("direction", threshold_m=0.1, engage_m=0.05),
                      DirectionPredictor)
    with pytest.raises(ValueError):
        make_predictor("oracle", threshold_m=0.1, engage_m=0.05)
