"""The robot learns where its own body blocks its arm (imitate_reach.body), no simulator."""

import dataclasses

import numpy as np

from devstages.stages.imitate_reach.body import blocked_joint, bounded_at


@dataclasses.dataclass(frozen=True)
class _Chain:
    joint_names: tuple
    lower: np.ndarray
    upper: np.ndarray


def test_a_free_arm_is_not_blocked_and_a_stopped_joint_is_found():
    assert blocked_joint([0.5, -0.2, 1.0], [0.51, -0.205, 0.99], 0.08) is None
    block = blocked_joint([0.5, -0.57, 1.0], [0.51, -0.385, 0.99], 0.08)
    assert block.joint == 1 and abs(block.lag_rad - 0.185) < 1e-9


def test_the_blocked_side_becomes_a_limit_short_of_the_contact():
    chain = _Chain(("a", "b"), np.array([-0.6, -1.0]), np.array([1.6, 1.0]))
    pushed_down = bounded_at(chain, blocked_joint([0.0, -0.57], [0.0, -0.385], 0.08), 0.05)
    assert np.allclose(pushed_down.lower, [-0.6, -0.335]) and np.allclose(pushed_down.upper,
                                                                           chain.upper)
    pushed_up = bounded_at(chain, blocked_joint([1.5, 0.0], [1.2, 0.0], 0.08), 0.05)
    assert np.allclose(pushed_up.upper, [1.15, 1.0]) and np.allclose(pushed_up.lower,
                                                                     chain.lower)
    assert chain.lower[1] == -1.0  # the given chain is unchanged
