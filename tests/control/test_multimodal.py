import numpy as np
import pytest

from devstages.control.multimodal import (
    CONTROLLERS, MultimodalReacher, ReachingGains, adaptive_factor, cartesian_limit_step,
    coherence_step, coherence_step_inverse, rest_coherence_step)
from reaching_chains import HOAP2_LEVERS_M, hoap2_chain, six_dof_chain

Q_MID = np.array([1.2, 0.3, -0.4, 1.0])


def problem(seed=0):
    rng = np.random.default_rng(seed)
    chain = hoap2_chain()
    jac = chain.jacobian(Q_MID)
    return jac, rng.normal(size=4) * 0.01, rng.normal(size=3) * 0.002, rng


def test_eq3_equals_its_inverse_weight_form():
    jac, dth, dx, rng = problem()
    for _ in range(20):
        w_theta = rng.uniform(0.01, 2.0, size=4)
        w_x = rng.uniform(0.01, 2.0, size=3)
        direct = coherence_step(jac, dth, dx, w_theta, w_x)
        inverse = coherence_step_inverse(jac, dth, dx, 1.0 / w_theta, 1.0 / w_x)
        np.testing.assert_allclose(direct, inverse, rtol=1e-9, atol=1e-13)


def test_eq3_limits():
    jac, dth, dx, _ = problem(1)
    w_theta = np.array([0.05, 0.05, 0.01, 0.01])
    # W^x -> 0: pure angular control
    np.testing.assert_allclose(coherence_step(jac, dth, dx, w_theta, 1e-12), dth, atol=1e-9)
    np.testing.assert_array_equal(coherence_step(jac, dth, dx, w_theta, 0.0), dth)
    # W^theta -> 0: the Cartesian displacement is tracked exactly, the joint VITE keeps the null space
    small = coherence_step(jac, dth, dx, 1e-9 * w_theta / w_theta.max(), 1.0)
    np.testing.assert_allclose(jac @ small, dx, atol=1e-9)
    np.testing.assert_allclose(small, cartesian_limit_step(jac, dth, dx, w_theta),
                               atol=1e-6)
    # W^theta = 0: the classical pseudo-inverse
    np.testing.assert_allclose(coherence_step(jac, dth, dx, 0.0, 1.0), np.linalg.pinv(jac) @ dx)


def test_eq4_rest_term_vanishes_with_zero_weight_and_pulls_to_rest():
    jac, dth, dx, _ = problem(2)
    w_theta, w_x = np.full(4, 0.05), np.ones(3)
    theta_rest = Q_MID + 0.3
    np.testing.assert_allclose(rest_coherence_step(jac, dth, dx, w_theta, w_x, 0.0, Q_MID, theta_rest),
                               coherence_step(jac, dth, dx, w_theta, w_x), atol=1e-12)
    huge = rest_coherence_step(jac, dth, dx, w_theta, w_x, 1e9, Q_MID, theta_rest)
    np.testing.assert_allclose(huge, theta_rest - Q_MID, atol=1e-6)


def test_adaptive_weights_vanish_at_a_limit():
    chain = hoap2_chain()
    lo, hi = chain.lower, chain.upper
    np.testing.assert_allclose(adaptive_factor(lo, lo, hi), 0.0, atol=1e-15)
    np.testing.assert_allclose(adaptive_factor(hi, lo, hi), 0.0, atol=1e-15)
    np.testing.assert_allclose(adaptive_factor(0.5 * (lo + hi), lo, hi), 1.0)
    # a joint at its limit is controlled purely angularly, whatever the Cartesian VITE wants
    theta = Q_MID.copy()
    theta[3] = hi[3]
    reacher = MultimodalReacher(chain, ReachingGains("adaptive"), levers_m=HOAP2_LEVERS_M)
    reacher.theta = theta
    w = reacher.weights()
    assert w["wa"][3] == pytest.approx(0.0, abs=1e-15) and np.all(w["wa"][:3] > 0)
    jac, dth, dx, _ = problem(3)
    out = coherence_step_inverse(chain.jacobian(theta), dth, dx, w["wa"], w["wc"])
    assert out[3] == pytest.approx(dth[3], abs=1e-15)
    assert not np.allclose(out[:3], dth[:3])
    # every joint at a limit: the whole controller is angular
    all_limits = coherence_step_inverse(chain.jacobian(lo), dth, dx, adaptive_factor(lo, lo, hi), 1.0)
    np.testing.assert_allclose(all_limits, dth, atol=1e-15)


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("make_chain,levers", [(hoap2_chain, HOAP2_LEVERS_M), (six_dof_chain, None)])
def test_every_controller_reaches_a_central_target(controller, make_chain, levers):
    chain = make_chain()
    q0 = 0.5 * (chain.lower + chain.upper)
    q_goal = q0 + 0.25 * (chain.upper - chain.lower) * np.array([0.6, -0.4, 0.5, 0.3, 0.2, -0.3][:chain.n_joints])
    target = chain.position(q_goal)
    reacher = MultimodalReacher(chain, ReachingGains(controller, alpha=0.08, beta=0.02), levers_m=levers)
    reacher.start(q0, target)
    for _ in range(500):
        q = reacher.step()
        assert np.all(q >= chain.lower - 1e-12) and np.all(q <= chain.upper + 1e-12)
    assert np.linalg.norm(chain.position(q) - target) < 2e-3


def test_moving_and_switching_targets_keep_joint_velocity_continuous():
    chain = hoap2_chain()
    q0 = 0.5 * (chain.lower + chain.upper)
    a = chain.position(q0 + np.array([0.4, -0.3, 0.2, 0.3]))
    b = chain.position(q0 + np.array([-0.3, 0.3, -0.2, 0.1]))
    reacher = MultimodalReacher(chain, ReachingGains("adaptive", go_ramp_steps=30),
                                levers_m=HOAP2_LEVERS_M)
    reacher.start(q0, a)
    qs = [q0]
    for k in range(600):
        if 50 <= k < 150:  # the target drifts a little every step ...
            reacher.set_target(a + (k - 50) * np.array([0.0, 0.0002, 0.0]))
        if k == 150:  # ... then switches to another place
            reacher.set_target(b)
        qs.append(reacher.step())
    v = np.diff(np.array(qs), axis=0)
    dv = np.linalg.norm(np.diff(v, axis=0), axis=1)
    assert dv[148:153].max() <= 1.5 * dv[np.r_[0:148, 153:dv.size]].max()
    assert np.linalg.norm(chain.position(qs[-1]) - b) < 2e-3
