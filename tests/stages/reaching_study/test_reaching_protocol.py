"""The study's measurement protocol on a kinematic stand-in for the world (no pybullet).

A movement must end when the hand has settled (never at a fixed step count, never padded), the
cap must be reported when hit, and the per-movement figures must be the known ones for a
minimum-jerk hand.
"""

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from devstages.control.multimodal import MultimodalReacher, ReachingGains
from devstages.metrics.smoothness import minimum_jerk_isj, minimum_jerk_trajectory
from devstages.stages.reaching_study.experiment import PRE_SAMPLES, Trace, execute, score_trace
from devstages.stages.reaching_study.params import ReachingStudyParams

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "control"))
from reaching_chains import HOAP2_LEVERS_M, hoap2_chain  # noqa: E402


class LagWorld:
    """Joints follow the command through a first-order lag (time constant tau_s); the hand is the
    chain's FK of the joints. `jitter_m` adds a hand tremor that never settles."""

    def __init__(self, chain, tau_s=0.03, jitter_m=0.0):
        self.chain, self.tau_s, self.jitter_m = chain, tau_s, jitter_m
        self.dt_s = 1.0 / 240.0
        self.q = 0.5 * (chain.lower + chain.upper)
        self.cmd = self.q.copy()
        self.steps = 0
        self.truth = SimpleNamespace(link_position=self._hand, joint_state=lambda: {"arm": self.q})

    def _hand(self, name):
        wobble = self.jitter_m * np.sin(0.7 * self.steps) * np.array([1.0, 0.0, 0.0])
        return self.chain.position(self.q) + wobble

    def set_joints(self, group, q):
        self.q = np.array(q, dtype=float)

    def command_joints(self, group, q):
        self.cmd = np.array(q, dtype=float)

    def step(self, n=1):
        for _ in range(n):
            self.q = self.q + (self.cmd - self.q) * (self.dt_s / self.tau_s)
            self.steps += 1


def _movement(world, **params):
    chain = world.chain
    p = ReachingStudyParams(**{"levers_m": HOAP2_LEVERS_M, "max_steps": 2000, **params})
    lower, upper = chain.lower, chain.upper
    q0 = lower + 0.35 * (upper - lower)
    target = chain.position(lower + 0.55 * (upper - lower))
    reacher = MultimodalReacher(chain, ReachingGains("multimodal", go_ramp_steps=p.go_ramp_steps),
                                levers_m=HOAP2_LEVERS_M)
    tr = execute(world, reacher, q0, target, p, 3)
    return tr, score_trace(tr, lower, upper, p), p


def test_a_movement_ends_when_the_hand_has_settled_not_at_a_fixed_count():
    tr, sc, p = _movement(LagWorld(hoap2_chain()))
    assert not tr.capped and sc.capped == 0.0
    hold = int(round(p.settle_hold_s / tr.dt_s))
    speed = np.linalg.norm(np.diff(tr.hand_m, axis=0), axis=1) / tr.dt_s
    assert np.all(speed[-hold:] < p.settle_speed_m_s)  # slow for the whole hold at the end ...
    assert speed.max() > 50 * p.settle_speed_m_s       # ... after a real movement
    assert 100 < len(tr.hand_m) - 1 < p.max_steps
    assert sc.final_error_mm < 1.0 and sc.path_ratio > 0.99
    # a stricter threshold makes the same movement longer: the end is the settling, not a count
    tr_strict, _, _ = _movement(LagWorld(hoap2_chain()), settle_speed_m_s=0.0002)
    assert len(tr_strict.hand_m) > len(tr.hand_m)
    # the rest before onset is measured (the arm held still at the start), not invented
    assert tr.pre_hand_m.shape == (PRE_SAMPLES, 3)
    np.testing.assert_allclose(tr.pre_hand_m, tr.hand_m[:1].repeat(PRE_SAMPLES, 0), atol=1e-6)


def test_a_hand_that_never_settles_hits_the_cap_and_says_so():
    tr, sc, p = _movement(LagWorld(hoap2_chain(), jitter_m=0.002), max_steps=300)
    assert tr.capped and sc.capped == 1.0
    assert len(tr.hand_m) - 1 == 300


def _trace(hand, dt, target=None, rest_samples=20):
    hand = np.vstack([hand, np.repeat(hand[-1:], rest_samples, 0)])  # held still, as measured
    n = len(hand)
    q = np.zeros((n, 4))
    target = hand[-1] if target is None else target
    return Trace(hand_m=hand, q_meas=q, qd_meas=q, targets_m=np.repeat(target[None], n, 0),
                 dt_s=dt, pre_hand_m=np.repeat(hand[:1], PRE_SAMPLES, 0),
                 pre_q_meas=np.zeros((PRE_SAMPLES, 4)))


def test_scores_of_a_minimum_jerk_hand_are_the_analytic_ones():
    dt, duration = 0.0125, 2.0
    start, end = np.array([0.15, -0.1, 0.75]), np.array([0.05, -0.2, 0.9])
    hand = minimum_jerk_trajectory(start, end, duration, dt)
    d = float(np.linalg.norm(end - start))
    p = ReachingStudyParams(tolerance_m=1e-9)  # T = the whole movement
    lim = (-np.ones(4), np.ones(4))
    sc = score_trace(_trace(hand, dt), *lim, p)
    assert sc.isj == pytest.approx(minimum_jerk_isj(d, duration), rel=0.03)
    assert sc.dimensionless_jerk == pytest.approx(720.0, rel=0.03)
    assert sc.path_ratio == pytest.approx(1.0, abs=1e-9) and sc.final_error_mm < 1e-9
    # the same movement twice as fast: 32x the raw ISJ, the same dimensionless jerk
    fast = minimum_jerk_trajectory(start, end, duration / 2, dt)
    sc_fast = score_trace(_trace(fast, dt), *lim, p)
    assert sc_fast.isj == pytest.approx(32.0 * sc.isj, rel=0.05)
    assert sc_fast.dimensionless_jerk == pytest.approx(sc.dimensionless_jerk, rel=0.05)
    # stopping 4 cm short: the path is measured against the TARGET, and the error is reported
    short_end = end + 0.04 * (start - end) / d
    short = minimum_jerk_trajectory(start, short_end, duration, dt)
    sc_short = score_trace(_trace(short, dt, target=end), *lim, p)
    assert sc_short.final_error_mm == pytest.approx(40.0, rel=1e-6)
    assert sc_short.path_ratio == pytest.approx((d - 0.04) / d, rel=1e-6)
    assert np.isnan(sc_short.reach_time_s)
