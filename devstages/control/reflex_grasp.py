"""The grasping hand posture and the reflex grasp (D5.2 section 4.2: "the hand closing after
touch").

`GraspFamily`: the arm postures a grasp uses, a 3-D family so that visual servoing has as many
joints to drive as the hand has positions to reach. Three *servo joints* (shoulder flexion,
shoulder rotation, elbow by default) move the hand; the shoulder abduction is held (the elbow out,
clear of the table); the two wrist joints are solved from the robot's own kinematics so the hand
points forward and `approach_down_rad` below the horizontal with the jaws closing horizontally.
Why that orientation: measured on baltazar (shoulder 17 cm above the table), a level hand drives
the elbow into the table for objects nearer than ~35 cm, a hand pointing straight down cannot
reach past ~30 cm; 0.6 rad down grasps a ball anywhere on the reachable right half of the table.
The grasp approaches along the hand's own axis: from a pre-grasp point behind-above the object,
forward until the touch sensors feel contact.

Works on any KinematicChain-like `hand` chain (pose, position; joints = the arm group's joints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devstages.control.fast_linalg import solve as _solve
from devstages.kinematics import clip


_WRIST_DAMPING = 1e-6 * np.eye(2)  # the wrist solve's Levenberg term (made once)
_SERVO_DAMPING = 1e-4 * np.eye(3)  # the servo-joint solve's


def _norm(v: np.ndarray) -> float:
    """np.linalg.norm of a real vector, computed as it computes it (sqrt of v.dot(v)) without
    its checks: the solves below take a few norms per pose."""
    return math.sqrt(v.dot(v))


@dataclass
class GraspFamily:
    hand_chain: object                  # torso -> palm centre (robot's own model)
    joint_names: tuple[str, ...]        # the arm group's joints (the chain's joints)
    servo_joints: tuple[str, ...] = ("shoulder_flexion", "shoulder_rotation", "elbow")
    held: tuple[tuple[str, float], ...] = (("shoulder_abduction", 0.3),)
    wrist_joints: tuple[str, str] = ("wrist_rotation", "wrist_flexion")
    approach_down_rad: float = 0.6

    def __post_init__(self) -> None:
        names = list(self.joint_names)
        self.servo_idx = [names.index(j) for j in self.servo_joints]
        self.wrist_idx = [names.index(j) for j in self.wrist_joints]
        self.held_idx = [(names.index(j), float(v)) for j, v in self.held]
        # the same joints as index arrays: numpy turns a list index into one on every use
        self._servo_at, self._wrist_at = np.array(self.servo_idx), np.array(self.wrist_idx)
        self.lower = np.asarray(self.hand_chain.lower, dtype=float)
        self.upper = np.asarray(self.hand_chain.upper, dtype=float)
        self._wrist = np.zeros(2)
        self._servo_lo, self._servo_hi = self.servo_lower(), self.servo_upper()
        self._wrist_lo, self._wrist_hi = self.lower[self.wrist_idx], self.upper[self.wrist_idx]
        self._last_pose_q, self._last_pose = None, None  # the wrist solve's last evaluation
        self._sin_of = (None, None)  # (approach_down_rad, its sine)

    # ---- postures ------------------------------------------------------------------------------
    def servo_lower(self) -> np.ndarray:
        return self.lower[self.servo_idx]

    def servo_upper(self) -> np.ndarray:
        return self.upper[self.servo_idx]

    def servo_of(self, q) -> np.ndarray:
        return np.asarray(q, dtype=float)[self.servo_idx].copy()

    def _orientation_residual(self, q, pose_of=None) -> np.ndarray:
        pose = (pose_of or self.hand_chain.pose)(q)
        # the hand points along its -z axis; z of that axis = -sin(down); jaws close along local y
        return np.array([pose[2, 2] - self._sin_down(), pose[2, 1]])

    def _sin_down(self):
        """np.sin(approach_down_rad), computed once per value (the wrist solve asks per pose)."""
        if self._sin_of[0] != self.approach_down_rad:
            self._sin_of = (self.approach_down_rad, np.sin(self.approach_down_rad))
        return self._sin_of[1]

    # wrist starts tried, in order, when the warm start does not converge
    WRIST_STARTS = ((0.0, 0.0), (0.8, -0.8), (-0.8, -0.8), (0.8, 0.8), (-0.8, 0.8))

    def posture(self, servo) -> np.ndarray:
        """The full arm posture for servo-joint values (wrist solved, warm-started). A warm start
        that does not converge (a wrist driven against its limit, a local minimum with the hand
        pointing elsewhere) is not kept: the solve restarts from fixed starts, so one bad posture
        cannot carry over to every later one."""
        return self.posture_pose(servo)[0]

    def posture_pose(self, servo) -> tuple[np.ndarray, np.ndarray]:
        """(posture, the hand's 4x4 pose there): `posture` and the pose it was solved to."""
        q = np.zeros(len(self.joint_names))
        q[self._servo_at] = clip(servo, self._servo_lo, self._servo_hi)
        for i, v in self.held_idx:
            q[i] = v
        pose_of = self._wrist_pose_function(q)
        best, best_r = None, np.inf
        for start in (self._wrist,) + self.WRIST_STARTS:
            wrist, r = self._solve_wrist(q, np.array(start, dtype=float), pose_of)
            if r < best_r:
                best, best_r = wrist, r
            if r < 1e-5:
                break
        q[self._wrist_at] = best
        if best_r < 1e-5:
            self._wrist = best
        last_q = self._last_pose_q
        pose = self._last_pose if last_q is not None and (last_q == q).all() else pose_of(q)
        return q, pose

    def _wrist_pose_function(self, q):
        """The hand pose as a function of the posture, for postures that differ from q in the
        wrist only: the joints before the wrist are carried once (the chain's `prefix_pose`, bit
        for bit the same pose), and the last pose is kept for the posture's own position."""
        chain = self.hand_chain
        first = min(self.wrist_idx)
        if hasattr(chain, "suffix_poses"):  # the joints before the first wrist joint are fixed
            compute = chain.suffix_poses(chain.prefix_pose(q, first), first)
        else:
            compute = chain.pose

        def pose_of(qq):
            pose = compute(qq)
            self._last_pose_q, self._last_pose = qq.copy(), pose
            return pose
        return pose_of

    def _solve_wrist(self, q, wrist, pose_of=None) -> tuple[np.ndarray, float]:
        """Gauss-Newton on the two wrist joints; (wrist, residual norm). q is modified."""
        lo, hi = self._wrist_lo, self._wrist_hi
        wrist = clip(wrist, lo, hi)
        r_norm = None  # the residual's norm at q as it is, once known
        for _ in range(12):
            q[self._wrist_at] = wrist
            r = self._orientation_residual(q, pose_of)
            r_norm = _norm(r)
            if r_norm < 1e-7:
                break
            jac = np.empty((2, 2))
            for k in range(2):
                dq = q.copy()
                dq[self.wrist_idx[k]] += 1e-5
                jac[:, k] = (self._orientation_residual(dq, pose_of) - r) / 1e-5
            step = _solve(jac.T @ jac + _WRIST_DAMPING, -jac.T @ r)
            moved = clip(wrist + clip(step, -0.5, 0.5), lo, hi)
            if (moved == wrist).all():
                # held at a limit: every later iteration would compute this same step (a
                # third of the iterations, on the postures whose orientation is out of reach)
                break
            wrist = moved
            r_norm = None
        if r_norm is None:  # the last step moved the wrist: its residual is not known yet
            q[self._wrist_at] = wrist
            r_norm = _norm(self._orientation_residual(q, pose_of))
        return wrist, r_norm

    def hand_position(self, servo) -> np.ndarray:
        return self.posture_pose(servo)[1][:3, 3].copy()

    def approach_axis(self, servo) -> np.ndarray:
        """Unit vector the hand points along (the approach direction), own model."""
        return -self.posture_pose(servo)[1][:3, 2]

    def solve(self, target_m, servo_start, *, iterations: int = 40,
              tolerance_m: float = 2e-4) -> tuple[np.ndarray, float]:
        """Servo-joint values putting the (model) palm centre at target_m; returns (servo, error).
        Gauss-Newton on a Jacobian measured once by finite differences through the wrist
        solution, then carried by Broyden's rank-one update (D5.2's rule for the image
        Jacobian) from each step's own move; measured again when a step made no progress. A
        finite-difference Jacobian costs three more wrist solves per step: on a 12 x 20 grid of
        table targets the secant version takes 36 % less CPU, with the same targets solved."""
        target = np.asarray(target_m, dtype=float)
        s = clip(np.asarray(servo_start, dtype=float), self._servo_lo, self._servo_hi)
        x = self.hand_position(s)
        jac, err = None, np.inf
        for _ in range(iterations):
            e = target - x
            err = _norm(e)
            if err < tolerance_m:
                break
            if jac is None:
                jac = self.jacobian_m(s, x)
            step = _solve(jac.T @ jac + _SERVO_DAMPING, jac.T @ e)
            norm = _norm(step)
            if norm > 0.2:
                step *= 0.2 / norm
            s_new = clip(s + step, self._servo_lo, self._servo_hi)
            x_new = self.hand_position(s_new)
            ds = s_new - s
            moved = ds.dot(ds)
            if _norm(target - x_new) >= err:
                jac = None  # the secant model led astray: measure it again where the step ends
            elif moved > 0.0:
                jac = jac + np.outer((x_new - x) - jac @ ds, ds) / moved
            s, x = s_new, x_new
        return s, err

    def jacobian_m(self, servo, x=None, h: float = 1e-4) -> np.ndarray:
        """d(palm centre)/d(servo joints) by finite differences through the wrist solution."""
        x = self.hand_position(servo) if x is None else x
        jac = np.empty((3, len(self.servo_idx)))
        for k in range(len(self.servo_idx)):
            d = np.array(servo, dtype=float)
            d[k] += h
            jac[:, k] = (self.hand_position(d) - x) / h
        self.posture(servo)  # leave the warm start at the nominal posture
        return jac


def touched(touch: dict[str, float], threshold_n: float) -> bool:
    """The reflex trigger: any touch sensor (palm, fingers, thumb) above the threshold. The robot
    cannot tell the table from an object: whatever it touches, it closes on."""
    return any(force > threshold_n for force in touch.values())
