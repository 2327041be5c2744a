import numpy as np

from devstages.control.ik import nearest_ik
from reaching_chains import hoap2_chain, six_dof_chain


def test_ik_reaches_inside_limits_and_prefers_the_nearest_posture():
    chain = hoap2_chain()
    rng = np.random.default_rng(4)
    for _ in range(10):
        q_goal = rng.uniform(chain.lower, chain.upper)
        q_now = np.clip(q_goal + rng.normal(scale=0.3, size=4), chain.lower, chain.upper)
        target = chain.position(q_goal)
        res = nearest_ik(chain, target, q_now, rng=rng)
        assert res.reachable and res.error_m < 1e-3
        assert np.all(res.q >= chain.lower) and np.all(res.q <= chain.upper)
        # at least as near the current posture as the posture that generated the target
        assert np.linalg.norm(res.q - q_now) <= np.linalg.norm(q_goal - q_now) + 1e-6


def test_ik_on_a_six_dof_arm_and_an_unreachable_target():
    chain = six_dof_chain()
    q_now = 0.5 * (chain.lower + chain.upper)
    target = chain.position(q_now + 0.2)
    res = nearest_ik(chain, target, q_now)
    assert res.reachable and res.error_m < 1e-3
    far = nearest_ik(chain, np.array([2.0, 0.0, 0.0]), q_now)
    assert not far.reachable
    assert np.all(far.q >= chain.lower) and np.all(far.q <= chain.upper)
