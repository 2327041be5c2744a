"""The arm synergy: the 3-D manifold of arm postures the robot babbles on and reaches with.

Why a synergy: the arm has more joints than a hand position has coordinates, so babbling and
reaching move on a 3-D family of postures q(z), z in [-1, 1]^3, and head -> arm is a function.

Two parts, both from configuration (nothing robot-specific here):
- a linear part q = clip(centre + A z) over the joints that place the hand. Its latent axes
  need not be single joints: an axis that moves shoulder and elbow together keeps the elbow
  high while the hand goes down to a table, which a box of single-joint ranges cannot do.
- an optional palm hold (`PalmHold`): two wrist joints solved, with the robot's OWN kinematic
  model, so that the palm keeps one orientation everywhere on the manifold (the approach axis at
  a fixed elevation, the jaw axis level). That is what makes every posture of the map a
  posture from which a two-jaw grasp can close on an object, and it keeps the hand marker
  facing the eyes. Under a wrong kinematic model the real palm is off by the model error; the
  map is learned from the real hand, so reaching is unaffected.

The latent coordinates of a posture are exact (least squares over the linear joints only), so
`latent(posture(z)) == z` up to joint-limit clipping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.kinematics import KinematicChain


@dataclass(frozen=True)
class PalmHold:
    """Two arm joints that hold the palm's orientation, solved on the robot's own chain."""

    joint_indices: tuple[int, int]          # in the arm group's joint order
    chain: KinematicChain                   # arm base -> palm tip; its joints are arm joints
    chain_to_arm: tuple[int, ...]           # chain joint i is arm joint chain_to_arm[i]
    approach_axis: tuple[float, float, float]  # palm-frame axis pointing where the hand goes
    approach_elevation_rad: float           # held elevation of that axis (0: horizontal)
    level_axis: tuple[float, float, float]  # palm-frame axis held horizontal (the jaws' axis)

    def errors(self, q_arm: np.ndarray, pose_of=None) -> np.ndarray:
        """(approach elevation error, level-axis tilt) as sines: zero when the palm is held.
        `pose_of`: the chain's pose as a function of its joints (default `chain.pose`)."""
        q_chain = np.asarray(q_arm, float)[list(self.chain_to_arm)]
        rotation = (pose_of or self.chain.pose)(q_chain)[:3, :3]
        approach = rotation @ np.asarray(self.approach_axis, float)
        level = rotation @ np.asarray(self.level_axis, float)
        return np.array([approach[2] - np.sin(self.approach_elevation_rad), level[2]])

    def _hold_pose_function(self, q_arm: np.ndarray):
        """`chain.pose` for postures that differ from q_arm in the hold joints only: the joints
        before the first of them carried once (`prefix_pose`, bit for bit the same poses)."""
        chain = self.chain
        if not hasattr(chain, "suffix_poses"):
            return chain.pose
        where = [self.chain_to_arm.index(j) for j in self.joint_indices if j in self.chain_to_arm]
        first = min(where, default=chain.n_joints)
        q_chain = np.asarray(q_arm, float)[list(self.chain_to_arm)]
        return chain.suffix_poses(chain.prefix_pose(q_chain, first), first)

    def solve(self, q_arm: np.ndarray, lower: np.ndarray, upper: np.ndarray, *,
              iterations: int = 8, tol: float = 1e-6) -> np.ndarray:
        """q_arm with the two hold joints moved (damped Gauss-Newton, numeric Jacobian)."""
        q = np.array(q_arm, float)
        idx = list(self.joint_indices)
        pose_of = self._hold_pose_function(q)  # only the hold joints move below
        for _ in range(iterations):
            err = self.errors(q, pose_of)
            if np.max(np.abs(err)) < tol:
                break
            jac = np.empty((2, 2))
            for k, j in enumerate(idx):
                dq = q.copy()
                dq[j] += 1e-6
                jac[:, k] = (self.errors(dq, pose_of) - err) / 1e-6
            step = np.linalg.solve(jac.T @ jac + 1e-6 * np.eye(2), -jac.T @ err)
            q[idx] = np.clip(q[idx] + step, lower[idx], upper[idx])
        return q

    def to_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        c = self.chain
        return {f"{prefix}joint_indices": np.array(self.joint_indices),
                f"{prefix}chain_to_arm": np.array(self.chain_to_arm),
                f"{prefix}axes": np.array([self.approach_axis, self.level_axis], float),
                f"{prefix}elevation_rad": np.array(self.approach_elevation_rad),
                f"{prefix}chain_names": np.array(c.joint_names),
                f"{prefix}chain_origins": c.joint_origins, f"{prefix}chain_axes": c.joint_axes,
                f"{prefix}chain_prismatic": np.array(c.prismatic),
                f"{prefix}chain_lower": c.lower, f"{prefix}chain_upper": c.upper,
                f"{prefix}chain_base": c.base_pose, f"{prefix}chain_tip": c.tip_offset}

    @classmethod
    def from_arrays(cls, data, prefix: str) -> "PalmHold":
        chain = KinematicChain(tuple(str(n) for n in data[f"{prefix}chain_names"]),
                               data[f"{prefix}chain_origins"], data[f"{prefix}chain_axes"],
                               tuple(bool(b) for b in data[f"{prefix}chain_prismatic"]),
                               data[f"{prefix}chain_lower"], data[f"{prefix}chain_upper"],
                               data[f"{prefix}chain_base"], data[f"{prefix}chain_tip"])
        axes = data[f"{prefix}axes"]
        return cls(tuple(int(i) for i in data[f"{prefix}joint_indices"]), chain,
                   tuple(int(i) for i in data[f"{prefix}chain_to_arm"]),
                   tuple(float(v) for v in axes[0]), float(data[f"{prefix}elevation_rad"]),
                   tuple(float(v) for v in axes[1]))


@dataclass(frozen=True)
class ArmSynergy:
    """q(z) = hold(clip(centre + A z)): the 3-D manifold of arm postures babbling moves on."""

    joint_names: tuple[str, ...]
    centre_rad: np.ndarray  # (n,)
    matrix: np.ndarray  # (n, 3)
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    hold: PalmHold | None = None

    @property
    def linear_joints(self) -> np.ndarray:
        """Indices of the joints the latent coordinates set directly (not the palm hold)."""
        held = set(self.hold.joint_indices) if self.hold is not None else set()
        return np.array([i for i in range(len(self.joint_names)) if i not in held])

    def posture(self, z) -> np.ndarray:
        """(n_arm,) for one z, (m, n_arm) for (m, 3)."""
        z = np.clip(np.asarray(z, float), -1.0, 1.0)
        if z.ndim > 1:
            return np.array([self.posture(zi) for zi in z]).reshape(len(z), -1)
        q = np.clip(self.centre_rad + self.matrix @ z, self.lower_rad, self.upper_rad)
        if self.hold is not None:
            q = self.hold.solve(q, self.lower_rad, self.upper_rad)
        return q

    def latent(self, q) -> np.ndarray:
        """Least-squares z of a posture over the linear joints (exact on the manifold)."""
        rows = self.linear_joints
        dq = np.asarray(q, float)[..., rows] - self.centre_rad[rows]
        z, *_ = np.linalg.lstsq(self.matrix[rows], dq.T, rcond=None)
        return np.clip(z.T, -1.0, 1.0)

    def to_arrays(self) -> dict[str, np.ndarray]:
        out = {"centre_rad": self.centre_rad, "matrix": self.matrix,
               "lower_rad": self.lower_rad, "upper_rad": self.upper_rad}
        if self.hold is not None:
            out.update(self.hold.to_arrays("hold_"))
        return out

    @classmethod
    def from_arrays(cls, joint_names, data) -> "ArmSynergy":
        hold = PalmHold.from_arrays(data, "hold_") if "hold_joint_indices" in data else None
        return cls(tuple(joint_names), data["centre_rad"], data["matrix"], data["lower_rad"],
                   data["upper_rad"], hold)
