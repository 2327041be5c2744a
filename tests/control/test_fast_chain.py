"""The cached chain is the reaching loop's kinematics: it must equal the URDF chain exactly."""

import numpy as np
import pytest

from devstages.control.fast_chain import CachedChain
from devstages.kinematics import KinematicChain, homogeneous, rotation_about_axis


def _chain(prismatic_last: bool) -> KinematicChain:
    rng = np.random.default_rng(3)
    n = 5
    origins = []
    for _ in range(n):
        axis = rng.normal(size=3)
        origins.append(homogeneous(rotation_about_axis(axis / np.linalg.norm(axis),
                                                       rng.uniform(-1, 1)), rng.normal(0, 0.1, 3)))
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return KinematicChain(
        joint_names=tuple(f"j{i}" for i in range(n)), joint_origins=np.array(origins),
        joint_axes=axes, prismatic=(False,) * (n - 1) + (prismatic_last,),
        lower=-np.ones(n), upper=np.ones(n),
        base_pose=homogeneous(rotation_about_axis(np.array([0, 0, 1.0]), 0.3), [0.1, 0, 0.5]),
        tip_offset=homogeneous(translation=[0.05, 0.0, 0.02]))


@pytest.mark.parametrize("prismatic_last", [False, True])
def test_cached_chain_equals_the_kinematic_chain(prismatic_last):
    chain = _chain(prismatic_last)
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
    chain = _chain(False)
    fast = CachedChain(chain)
    q = np.zeros(chain.n_joints)
    p0 = fast.position(q)
    p0[:] = 99.0  # a caller's change must not reach the cache
    np.testing.assert_allclose(fast.position(q), chain.position(q))
    q[0] = 0.5  # the same array changed in place: a new posture
    np.testing.assert_allclose(fast.position(q), chain.position(q))
    with pytest.raises(ValueError):
        fast.position(np.zeros(2))
