"""The cached chain is the reaching loop's kinematics: it must equal the URDF chain exactly."""

import numpy as np
import pytest

from devstages.control.fast_chain import CachedChain
from devstages.kinematics import KinematicChain

from chain_helpers import random_chain


@pytest.mark.parametrize("prismatic_last", [False, True])
def test_cached_chain_equals_the_kinematic_chain(prismatic_last):
    chain = random_chain(prismatic_last)
    fast = CachedChain(chain)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-1, 1, chain.n_joints)
        np.testing.assert_allclose(fast.jacobian(q), chain.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(fast.position(q), chain.position(q), atol=1e-12)
        np.testing.assert_allclose(fast.pose(q), chain.pose(q), atol=1e-12)
        for a, b in zip(fast.joint_frames(q), chain.joint_frames(q)):
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_the_cache_follows_the_posture_and_returns_copies():
    chain = random_chain(False)
    fast = CachedChain(chain)
    q = np.zeros(chain.n_joints)
    p0 = fast.position(q)
    p0[:] = 99.0  # a caller's change must not reach the cache
    np.testing.assert_allclose(fast.position(q), chain.position(q))
    q[0] = 0.5  # the same array changed in place: a new posture
    np.testing.assert_allclose(fast.position(q), chain.position(q))
    with pytest.raises(ValueError):
        fast.position(np.zeros(2))


def _reference_frames(chain: KinematicChain, q) -> list[np.ndarray]:
    """The forward pass as first written (np.eye and K @ K per joint and call)."""
    frames, pose = [], chain.base_pose
    for origin, axis, is_prismatic, qi in zip(chain.joint_origins, chain.joint_axes,
                                               chain.prismatic, q):
        pose = pose @ origin
        if is_prismatic:
            motion = np.eye(4)
            motion[:3, 3] = axis * qi
        else:
            x, y, z = axis
            k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            motion = np.eye(4)
            motion[:3, :3] = np.eye(3) + np.sin(qi) * k + (1.0 - np.cos(qi)) * (k @ k)
        pose = pose @ motion
        frames.append(pose)
    frames.append(pose @ chain.tip_offset)
    return frames


@pytest.mark.parametrize("prismatic_last", [False, True])
def test_kinematic_chain_is_bit_identical_to_its_first_forward_pass(prismatic_last):
    """The per-axis K and K @ K are cached for speed; every run's trajectories depend on this
    pass, so the cache must not change a single bit of it."""
    chain = random_chain(prismatic_last)
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(-3, 3, chain.n_joints)
        for a, b in zip(chain.joint_frames(q), _reference_frames(chain, q)):
            assert np.array_equal(a, b)
