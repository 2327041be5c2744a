"""The speed-ups of the forward kinematics and of the grasp's wrist solve compute the same numbers
as the plain computations, bit for bit (they only skip repeated work)."""

from pathlib import Path

import numpy as np
import pytest

from devstages.control.reflex_grasp import GraspFamily
from devstages.kinematics import homogeneous, rotation_about_axis
from devstages.sim.robot_spec import load_robot_spec
from devstages.sim.urdf_chain import build_chain, parse_joints

from chain_helpers import random_chain

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _reference_frames(chain, q):
    """The forward pass as it was written before the speed-up."""
    frames, pose = [], chain.base_pose
    for origin, axis, is_prismatic, qi in zip(chain.joint_origins, chain.joint_axes,
                                              chain.prismatic, np.asarray(q, float)):
        pose = pose @ origin
        motion = homogeneous(translation=axis * qi) if is_prismatic else \
            homogeneous(rotation_about_axis(axis, qi))
        pose = pose @ motion
        frames.append(pose)
    frames.append(pose @ chain.tip_offset)
    return frames


@pytest.mark.parametrize("prismatic_last", [False, True])
def test_a_pose_continued_from_a_prefix_is_the_pose_bit_for_bit(prismatic_last):
    chain = random_chain(prismatic_last)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-1, 1, chain.n_joints)
        frames = _reference_frames(chain, q)
        for got, want in zip(chain.joint_frames(q), frames):
            assert np.array_equal(got, want)
        jac = np.zeros((3, chain.n_joints))
        for i, frame in enumerate(frames[:-1]):
            axis = frame[:3, :3] @ chain.joint_axes[i]
            jac[:, i] = axis if chain.prismatic[i] else np.cross(axis, frames[-1][:3, 3]
                                                                 - frame[:3, 3])
        assert np.array_equal(chain.jacobian(q), jac)
        assert np.array_equal(chain.position(q), frames[-1][:3, 3])
        chain.joint_frames(q)[-1][:3, 3] += 1.0  # a caller's change to its copy changes nothing
        assert np.array_equal(chain.pose(q), frames[-1])
        for k in range(chain.n_joints + 1):
            prefix = chain.prefix_pose(q, k)
            assert np.array_equal(chain.pose_after(prefix, k, q), chain.pose(q))
            other = q.copy()
            other[k:] = rng.uniform(-1, 1, chain.n_joints - k)  # the prefix holds for these too
            assert np.array_equal(chain.pose_after(prefix, k, other), chain.pose(other))


@pytest.mark.parametrize("prismatic_last", [False, True])
def test_kept_motions_prefixes_and_suffixes_give_the_plain_poses_bit_for_bit(prismatic_last):
    """The chain keeps joint motions, prefix poses and suffix products by joint value: postures
    that share some joints (finite differences, a held joint, a solve's repeats, +0.0 and -0.0)
    get the poses the plain forward pass computes."""
    chain = random_chain(prismatic_last)
    rng = np.random.default_rng(4)
    q = rng.uniform(-1, 1, chain.n_joints)
    for _ in range(300):
        q = q.copy()
        q[rng.integers(chain.n_joints)] = rng.choice([rng.uniform(-1, 1), 0.0, -0.0])
        if rng.uniform() < 0.3:
            q[rng.integers(chain.n_joints)] += 1e-5  # a finite difference's step
        want = _reference_frames(chain, q)
        for k in range(chain.n_joints + 1):
            prefix = chain.prefix_pose(q, k)
            assert prefix.tobytes() == (want[k - 1] if k else chain.base_pose).tobytes()
            suffix = chain.suffix_poses(prefix, k)
            got = suffix(q)
            assert got.tobytes() == want[-1].tobytes()
            got[0, 3] += 1.0  # the caller's own copy
            assert suffix(q).tobytes() == want[-1].tobytes()
    assert 0 < len(chain._motions) and 0 < len(chain._prefixes)


class _PlainChain:
    """Only what a KinematicChain-like hand chain must offer: the family falls back to whole
    forward passes (the computation before the prefix speed-up)."""

    def __init__(self, chain) -> None:
        self._chain, self.lower, self.upper = chain, chain.lower, chain.upper

    def pose(self, q):
        return self._chain.pose(q)

    def position(self, q):
        return self._chain.position(q)


def test_the_wrist_solve_on_a_cached_prefix_equals_the_plain_solve_bit_for_bit():
    spec = load_robot_spec(BALTAZAR)
    base = np.eye(4)
    base[:3, 3] = spec.base_position_m
    chain = build_chain(parse_joints(spec.urdf_path), spec.tips["hand"], base)
    names = spec.groups["arm"].joints
    fast, plain = GraspFamily(chain, names), GraspFamily(_PlainChain(chain), names)
    rng = np.random.default_rng(1)
    servo = np.array((0.8, -0.3, 1.0))
    for k in range(12):
        target = [rng.uniform(0.22, 0.36), rng.uniform(-0.3, -0.05), rng.uniform(0.64, 0.75)]
        got, want = fast.solve(target, servo), plain.solve(target, servo)
        assert np.array_equal(got[0], want[0]) and got[1] == want[1]
        servo = got[0]
        for f in (fast.posture, fast.hand_position, fast.approach_axis, fast.jacobian_m):
            assert np.array_equal(f(servo), getattr(plain, f.__name__)(servo)), f.__name__
        assert np.array_equal(fast._wrist, plain._wrist)
        if k % 4 == 3:  # a warm start stuck at the wrist's limit: the restarts agree too
            fast._wrist = plain._wrist = np.array([-1.5, 0.0])


def test_clip_is_np_clip_bit_for_bit():
    from devstages.kinematics import clip
    rng = np.random.default_rng(2)
    lo, hi = np.array([-1.0, -0.5, 0.0]), np.array([1.0, 0.5, 0.0])
    for _ in range(2000):
        x = rng.normal(0, 1, 3)
        x[rng.integers(3)] = rng.choice([0.0, -0.0, 0.5, -0.5, np.nan, np.inf])
        for bounds in ((lo, hi), (-0.5, 0.5)):
            assert clip(x, *bounds).tobytes() == np.clip(x, *bounds).tobytes()


def test_the_solves_norm_is_np_linalg_norm_bit_for_bit():
    from devstages.control.reflex_grasp import _norm
    rng = np.random.default_rng(5)
    for _ in range(3000):
        v = rng.normal(0, 1, int(rng.integers(1, 4))) * 10.0 ** rng.integers(-160, 150)
        if rng.uniform() < 0.1:
            v[rng.integers(v.size)] = rng.choice([0.0, -0.0, np.nan, np.inf, -np.inf])
        want = float(np.linalg.norm(v))
        assert np.array_equal(_norm(v), want, equal_nan=True), v


def test_the_products_and_solves_written_for_speed_are_numpys_bit_for_bit():
    """ndarray.dot of two 4x4 poses is their `@`; the control loops' direct LAPACK calls are
    np.linalg.solve and np.linalg.lstsq, and a singular system still raises."""
    from devstages.control.fast_linalg import lstsq_solution, solve

    rng = np.random.default_rng(2)
    for _ in range(2000):
        a, b = rng.normal(size=(4, 4)), rng.normal(size=(4, 4))
        assert a.dot(b).tobytes() == (a @ b).tobytes()
    for n in (2, 3, 6, 7):
        for _ in range(300):
            jac = rng.normal(size=(3, n)) * 10.0 ** rng.integers(-6, 3)
            lhs = np.diag(rng.uniform(0.0, 0.1, n)) + jac.T @ jac
            b = rng.normal(size=n)
            assert solve(lhs + 1e-6 * np.eye(n), b).tobytes() == \
                np.linalg.solve(lhs + 1e-6 * np.eye(n), b).tobytes()
            assert lstsq_solution(lhs, b).tobytes() == \
                np.linalg.lstsq(lhs, b, rcond=None)[0].tobytes()
            wide, dx = rng.normal(size=(3, n)), rng.normal(size=3)  # a 3-D hand, n joints
            assert lstsq_solution(wide, dx).tobytes() == \
                np.linalg.lstsq(wide, dx, rcond=None)[0].tobytes()
    with pytest.raises(np.linalg.LinAlgError), pytest.warns(RuntimeWarning):
        solve(np.zeros((2, 2)), np.ones(2))
