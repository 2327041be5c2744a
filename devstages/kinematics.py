"""Serial kinematic chains in numpy, so controllers and perception run without a simulator.

The world layer builds a chain from the URDF (joint origins and axes); tests can build one by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

_IDENTITY_3 = np.eye(3)
_IDENTITY_4 = np.eye(4)
_FLOAT = np.dtype(float)
_MOTIONS_KEPT = 4096  # joint motions a chain keeps (then it starts afresh)


def rodrigues_pair(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, K @ K) of a unit axis, K @ v = axis x v: all Rodrigues' formula needs of the axis,
    so chains compute it once per joint."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return k, k @ k


def rotation_about_axis(axis: np.ndarray, angle_rad: float, cross=None) -> np.ndarray:
    """Rodrigues' formula: 3x3 rotation of `angle_rad` about the unit vector `axis`.
    `cross`, the axis's `rodrigues_pair`, may be given precomputed (same result)."""
    k, kk = cross if cross is not None else rodrigues_pair(axis)
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return _IDENTITY_3 + s * k + (1.0 - c) * kk


def _rotation_motion(angle_rad, cross_floats) -> np.ndarray:
    """homogeneous(rotation_about_axis(axis, angle_rad)) from the axis's K and K @ K as floats:
    each entry (I + s K) + (1 - c) K K summed and multiplied as numpy does it element by element
    (IEEE operations: the same numbers), without numpy's per-operation cost on a 3x3."""
    k, kk = cross_floats
    c, s = np.cos(angle_rad), np.sin(angle_rad)  # numpy's, as rotation_about_axis takes them
    s, v = float(s), float(1.0 - c)
    return np.array((1.0 + s * k[0] + v * kk[0], 0.0 + s * k[1] + v * kk[1],
                     0.0 + s * k[2] + v * kk[2], 0.0,
                     0.0 + s * k[3] + v * kk[3], 1.0 + s * k[4] + v * kk[4],
                     0.0 + s * k[5] + v * kk[5], 0.0,
                     0.0 + s * k[6] + v * kk[6], 0.0 + s * k[7] + v * kk[7],
                     1.0 + s * k[8] + v * kk[8], 0.0,
                     0.0, 0.0, 0.0, 1.0)).reshape(4, 4)


def clip(x, lower, upper) -> np.ndarray:
    """np.clip(x, lower, upper)'s value (NaN and signed zeros included) at a third of its cost:
    the control loops clip a few small vectors every step."""
    return np.minimum(np.maximum(x, lower), upper)


def homogeneous(rotation: np.ndarray | None = None, translation=None) -> np.ndarray:
    """4x4 transform from a 3x3 rotation and a translation (either may be omitted)."""
    t = _IDENTITY_4.copy()
    if rotation is not None:
        t[:3, :3] = rotation
    if translation is not None:
        t[:3, 3] = translation
    return t


@dataclass(frozen=True)
class KinematicChain:
    """Revolute/prismatic joints in series from a base frame to a tip frame.

    `joint_origins[i]` is the fixed transform from the previous joint's frame (the base for i=0)
    to joint i's frame at q=0; joint i moves about (or along) `joint_axes[i]` in its own frame;
    `tip_offset` goes from the last joint's frame to the tip.
    """

    joint_names: tuple[str, ...]
    joint_origins: np.ndarray  # (n, 4, 4)
    joint_axes: np.ndarray  # (n, 3) unit vectors in each joint's frame
    prismatic: tuple[bool, ...]
    lower: np.ndarray  # (n,) rad or m
    upper: np.ndarray
    base_pose: np.ndarray  # 4x4 world <- base
    tip_offset: np.ndarray  # 4x4 last joint <- tip

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @cached_property
    def _axis_cross_pairs(self) -> tuple:
        """Each joint axis's (K, K @ K), computed once: forward kinematics is the hot path of
        the grasp stages' wrist solves, and these depend on the axis only."""
        return tuple(rodrigues_pair(axis) for axis in self.joint_axes)

    @cached_property
    def _motions(self) -> dict:
        """(joint, value) -> the joint's 4x4 motion: a solve that varies some joints asks for
        the others' motions at unchanged values again and again (the held shoulder joint of a
        grasp posture, the wrist joint a finite difference does not move)."""
        return {}

    def _motion(self, i: int, qi) -> np.ndarray:
        """Joint i's 4x4 motion at value qi (shared: read only). A rotation is kept by value, so
        the same numbers as computing it anew (+0.0 and -0.0 give the same matrix; a
        translation by them would not, and costs nothing to make)."""
        if self.prismatic[i]:
            return homogeneous(translation=self.joint_axes[i] * qi)
        key = (i, float(qi))
        motion = self._motions.get(key)
        if motion is None:
            if len(self._motions) >= _MOTIONS_KEPT:
                self._motions.clear()
            motion = self._motions[key] = _rotation_motion(qi, self._axis_cross_floats[i])
        return motion

    @cached_property
    def _axis_cross_floats(self) -> tuple:
        """Each joint axis's (K, K @ K) as nine Python floats each, for `_rotation_motion`."""
        return tuple((tuple(k.ravel().tolist()), tuple(kk.ravel().tolist()))
                     for k, kk in self._axis_cross_pairs)

    @cached_property
    def _origins(self) -> tuple:
        """Each joint's origin as its own 4x4 array, so the hot path does not index the stack."""
        return tuple(self.joint_origins)

    def _moved(self, pose: np.ndarray, i: int, qi) -> np.ndarray:
        """`pose` (the frame before joint i) carried through joint i's origin and motion.
        `ndarray.dot` is the product `@` computes (the same BLAS call on two C-ordered 4x4
        arrays, bit for bit: tests/control/test_kinematics_speed.py), at half its cost on
        arrays this small."""
        return pose.dot(self._origins[i]).dot(self._motion(i, qi))

    def _check(self, q) -> np.ndarray:
        if type(q) is np.ndarray and q.dtype == _FLOAT and q.shape == (self.n_joints,):
            return q  # what np.asarray would return: the array itself
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint values, got shape {q.shape}")
        return q

    @cached_property
    def _last(self) -> list:
        """[q bytes, frames] of the last forward pass: a reaching step asks for the Jacobian at
        the posture whose hand position the step before computed."""
        return [None, None]

    def _frames(self, q) -> list[np.ndarray]:
        """joint_frames, shared with the last call's result (read only)."""
        q = self._check(q)
        key = q.tobytes()
        last = self._last
        if key == last[0]:
            return last[1]
        frames = []
        pose = self.base_pose
        for i in range(self.n_joints):
            pose = self._moved(pose, i, q[i])
            frames.append(pose)
        frames.append(pose @ self.tip_offset)
        last[0], last[1] = key, frames
        return frames

    def joint_frames(self, q) -> list[np.ndarray]:
        """World poses of each joint frame after it moved, followed by the tip pose."""
        return [frame.copy() for frame in self._frames(q)]

    @cached_property
    def _prefixes(self) -> dict:
        """q[:i + 1] (bytes) -> the pose after joint i: `prefix_pose`'s partial products (a
        finite difference in joint k leaves the frames before k as they were)."""
        return {}

    def prefix_pose(self, q, joints: int) -> np.ndarray:
        """World pose of the frame after the first `joints` joints moved (the base for 0): what
        `pose_after` continues from. A solve that varies only later joints (the grasp's wrist)
        computes it once. Shared with earlier calls: read only."""
        q = self._check(q)
        kept = self._prefixes
        if len(kept) >= _MOTIONS_KEPT:
            kept.clear()
        pose = self.base_pose
        for i in range(joints):
            key = q[:i + 1].tobytes()
            after = kept.get(key)
            if after is None:
                after = kept[key] = self._moved(pose, i, q[i])
            pose = after
        return pose

    def suffix_poses(self, prefix: np.ndarray, joints: int):
        """`lambda q: pose_after(prefix, joints, q)` for many q, each partial product kept (by
        the joint values it depends on): Gauss-Newton over the last joints with finite
        differences asks for postures that share all but one of them. Bit for bit
        `pose_after`; each returned pose is the caller's own."""
        kept: dict = {}
        n = self.n_joints

        def pose_of(q) -> np.ndarray:
            q = self._check(q)
            pose = prefix
            values = q[joints:].tobytes()  # q[joints:i + 1].tobytes() is its first 8 (i + 1 -
            for end, i in enumerate(range(joints, n), 1):  # joints) bytes
                key = values[:8 * end]
                after = kept.get(key)
                if after is None:
                    after = kept[key] = self._moved(pose, i, q[i])
                pose = after
            key = values + b"tip"
            tip = kept.get(key)
            if tip is None:
                tip = kept[key] = pose @ self.tip_offset
            return tip.copy()
        return pose_of

    def pose_after(self, prefix: np.ndarray, joints: int, q) -> np.ndarray:
        """4x4 world <- tip from `prefix_pose(q, joints)`: the same products in the same order
        as `pose`, so equal to `pose(q)` bit for bit (only q[joints:] is read)."""
        q = self._check(q)
        pose = prefix
        for i in range(joints, self.n_joints):
            pose = self._moved(pose, i, q[i])
        return pose @ self.tip_offset

    def pose(self, q) -> np.ndarray:
        """4x4 world <- tip."""
        return self._frames(q)[-1].copy()

    def position(self, q) -> np.ndarray:
        """Tip position in the world frame (m)."""
        return self._frames(q)[-1][:3, 3].copy()

    def jacobian(self, q) -> np.ndarray:
        """(3, n) position Jacobian d(tip position)/dq in the world frame."""
        frames = self._frames(q)
        tip = frames[-1][:3, 3]
        jac = np.zeros((3, self.n_joints))
        for i, (frame, is_prismatic) in enumerate(zip(frames[:-1], self.prismatic)):
            axis_world = frame[:3, :3] @ self.joint_axes[i]
            if is_prismatic:
                jac[:, i] = axis_world
            else:  # axis x lever, written out as np.cross computes it (a tenth of its cost)
                ax, ay, az = axis_world.tolist()
                rx, ry, rz = (tip - frame[:3, 3]).tolist()
                jac[0, i] = ay * rz - az * ry
                jac[1, i] = az * rx - ax * rz
                jac[2, i] = ax * ry - ay * rx
        return jac

    def clip(self, q) -> np.ndarray:
        """q clipped into the joint limits."""
        return np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
