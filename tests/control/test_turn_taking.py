"""The partner's turn seen from its hand: start, arrival at a goal, back at rest; the policy."""

import numpy as np
import pytest

from devstages.control.turn_taking import PartnerWatcher, TurnPolicy
from devstages.perception.multi_tracker import StereoView
from devstages.sim.demonstrator import min_jerk

DT = 0.05
REST = np.array([0.62, 0.0, 0.70])
GOAL = np.array([0.35, -0.1, 0.74])


def _segment(a, b, duration_s):
    return [a + min_jerk(k * DT / duration_s) * (b - a) for k in range(int(duration_s / DT))]


def _turn(jitter_m=0.006, seed=0):
    rng = np.random.default_rng(seed)
    path = ([REST] * 20 + _segment(REST, GOAL, 1.2) + [GOAL] * 12 + _segment(GOAL, REST, 1.2)
            + [REST] * 20)
    return [p + rng.normal(0.0, jitter_m, 3) for p in path]


def test_a_turn_gives_start_arrival_and_end_in_order():
    watcher = PartnerWatcher()
    for k, p in enumerate(_turn()):
        watcher.update(k * DT, p)
    events = [e for _, e in watcher.events]
    assert events == ["turn_start", "arrived", "turn_end"]
    times = dict((e, t) for t, e in watcher.events)
    assert 1.0 < times["turn_start"] < 1.6  # the hand left during the reach's first half
    assert 1.9 < times["arrived"] < 2.9  # slowing to a stop at the goal (reach ends at 2.2 s)
    assert times["turn_end"] > 3.9  # back at rest after the return (ends at 3.8 s)
    assert watcher.at_rest


def test_stereo_jitter_at_rest_starts_no_turn():
    watcher = PartnerWatcher()
    rng = np.random.default_rng(1)
    for k in range(200):
        watcher.update(k * DT, REST + rng.normal(0.0, 0.01, 3))
    assert watcher.phase == "rest" and watcher.events == []


EYES = np.array([0.05, 0.0, 1.0])


def _depth_jitter(points, std_m, rng):
    """Stereo's error: mostly along the line of sight from the eyes, `std_m` at the rest place
    and steeply less nearer the eyes (about 8 mm over the table, as measured)."""
    out = []
    rest_distance = np.linalg.norm(REST - EYES)
    for p in points:
        sight = (p - EYES) / np.linalg.norm(p - EYES)
        std = std_m * (np.linalg.norm(p - EYES) / rest_distance) ** 4
        out.append(p + rng.normal(0.0, std) * sight + rng.normal(0.0, 0.004, 3))
    return out


def test_depth_jitter_along_the_sight_is_discounted_given_the_eyes():
    rng = np.random.default_rng(2)
    resting = _depth_jitter([REST] * 200, 0.05, rng)
    plain = PartnerWatcher()
    for k, p in enumerate(resting):
        plain.update(k * DT, p)
    assert "turn_start" in [e for _, e in plain.events]  # plain distances: a false turn
    seen = PartnerWatcher()
    for k, p in enumerate(resting):
        seen.update(k * DT, p, view_from_m=EYES)
    assert seen.phase == "rest" and seen.events == []
    # and a real turn under the same jitter is still seen whole
    turn = PartnerWatcher()
    path = _depth_jitter(_turn(jitter_m=0.0), 0.05, np.random.default_rng(3))
    for k, p in enumerate(path):
        turn.update(k * DT, p, view_from_m=EYES)
    assert [e for _, e in turn.events] == ["turn_start", "arrived", "turn_end"]


def test_a_rest_in_the_noisiest_depth_is_learnt_as_the_eyes_baseline_says():
    """Under 0.01 rad encoders and 10 grey levels a resting hand's depth jumps by ~10 cm (std;
    pathway_noisiest seed 3) and the robot sees it rest for a moment only before the reach. With
    the fixed along-sight weight it is often not still there: the rest place was learnt at the
    goal and every later turn misread (goal accuracy 0.3). Learnt with the weight the eyes'
    baseline gives, each of ten turns starts from rest, during the reach's first half."""
    seen_from_rest = {"fixed": 0, "baseline": 0}
    for seed in range(10):
        path = ([REST] * 8 + _segment(REST, GOAL, 1.2) + [GOAL] * 12 + _segment(GOAL, REST, 1.2)
                + [REST] * 20)
        path = _depth_jitter(path, 0.12, np.random.default_rng(seed))
        eyes = StereoView(EYES - [0.0, 0.035, 0.0], EYES + [0.0, 0.035, 0.0])  # 7 cm apart
        for name, extra in (("fixed", {"view_from_m": EYES}), ("baseline", {"stereo": eyes})):
            watcher = PartnerWatcher()
            for k, p in enumerate(path):
                watcher.update(k * DT, p, **extra)
            first_t, first = watcher.events[0] if watcher.events else (None, None)
            seen_from_rest[name] += first == "turn_start" and 0.4 < first_t < 1.6
    assert seen_from_rest["baseline"] == 10
    assert seen_from_rest["fixed"] <= 7


def test_policy_waits_for_the_turn_or_anticipates():
    watcher = PartnerWatcher()
    watcher.phase = "acting"
    assert not TurnPolicy("turn").may_act(watcher, True, False)
    assert TurnPolicy("anticipate").may_act(watcher, True, False)
    assert not TurnPolicy("anticipate").may_act(watcher, False, False)  # nothing decided
    watcher.phase = "rest"
    assert TurnPolicy("turn").may_act(watcher, True, True)
    with pytest.raises(ValueError):
        TurnPolicy("interrupt")
