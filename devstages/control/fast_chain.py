"""A KinematicChain with its last forward kinematics cached: the reaching loop's hot path.

A multimodal control step needs the Jacobian at the current posture and the hand position at the
new one, and the next step needs the Jacobian there again: with the frames of the last posture
kept, each step costs one forward pass instead of three. The pass itself works on 3x3 rotations
with Rodrigues' cross-product matrices precomputed per joint (no 4x4 products, no np.eye or
np.cross per call), which profiling showed to be where the reaching study spent its time.
Results equal `devstages.kinematics.KinematicChain` to rounding (tests/control/test_fast_chain.py).
"""

from __future__ import annotations

import numpy as np

from devstages.kinematics import rodrigues_pair


class CachedChain:
    """Wraps a KinematicChain-like object (`joint_origins`, `joint_axes`, `prismatic`, `lower`,
    `upper`, `base_pose`, `tip_offset`); offers position, jacobian, pose, joint_frames."""

    def __init__(self, chain) -> None:
        self.chain = chain
        self.joint_names = tuple(chain.joint_names)
        self.lower = np.asarray(chain.lower, dtype=float)
        self.upper = np.asarray(chain.upper, dtype=float)
        self.n_joints = len(self.joint_names)
        origins = np.asarray(chain.joint_origins, dtype=float)
        self._origin_r = origins[:, :3, :3].copy()
        self._origin_t = origins[:, :3, 3].copy()
        self._axes = np.asarray(chain.joint_axes, dtype=float)
        self._prismatic = tuple(bool(p) for p in chain.prismatic)
        self._k = [rodrigues_pair(axis) for axis in self._axes]
        base = np.asarray(chain.base_pose, dtype=float)
        self._base_r, self._base_t = base[:3, :3].copy(), base[:3, 3].copy()
        tip = np.asarray(chain.tip_offset, dtype=float)
        self._tip_r, self._tip_t = tip[:3, :3].copy(), tip[:3, 3].copy()
        self._q: np.ndarray | None = None
        self._rots: list[np.ndarray] = []
        self._origins: list[np.ndarray] = []
        self._tip_rot = np.eye(3)
        self._tip_pos = np.zeros(3)

    def _forward(self, q) -> None:
        q = np.asarray(q, dtype=float)
        if self._q is not None and q.shape == self._q.shape and np.array_equal(q, self._q):
            return
        if q.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint values, got shape {q.shape}")
        rot, pos = self._base_r, self._base_t
        rots, origins = [], []
        for i in range(self.n_joints):
            pos = pos + rot @ self._origin_t[i]
            rot = rot @ self._origin_r[i]
            if self._prismatic[i]:
                pos = pos + rot @ (self._axes[i] * q[i])
            else:
                k, kk = self._k[i]
                rot = rot @ (np.eye(3) + np.sin(q[i]) * k + (1.0 - np.cos(q[i])) * kk)
            rots.append(rot)
            origins.append(pos)
        self._tip_pos = pos + rot @ self._tip_t
        self._tip_rot = rot @ self._tip_r
        self._rots, self._origins, self._q = rots, origins, q.copy()

    def position(self, q) -> np.ndarray:
        self._forward(q)
        return self._tip_pos.copy()

    def pose(self, q) -> np.ndarray:
        self._forward(q)
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = self._tip_rot, self._tip_pos
        return out

    def joint_frames(self, q) -> list[np.ndarray]:
        self._forward(q)
        frames = []
        for rot, pos in zip(self._rots + [self._tip_rot], self._origins + [self._tip_pos]):
            f = np.eye(4)
            f[:3, :3], f[:3, 3] = rot, pos
            frames.append(f)
        return frames

    def jacobian(self, q) -> np.ndarray:
        self._forward(q)
        jac = np.empty((3, self.n_joints))
        tip = self._tip_pos
        for i in range(self.n_joints):
            a = self._rots[i] @ self._axes[i]
            if self._prismatic[i]:
                jac[:, i] = a
            else:
                r = tip - self._origins[i]
                jac[0, i] = a[1] * r[2] - a[2] * r[1]
                jac[1, i] = a[2] * r[0] - a[0] * r[2]
                jac[2, i] = a[0] * r[1] - a[1] * r[0]
        return jac

    def clip(self, q) -> np.ndarray:
        return np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
