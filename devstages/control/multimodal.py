"""The EPFL multimodal reaching controller (D5.2 section 2.3): two VITEs made coherent each step.

One VITE runs in joint space (towards theta_T from `nearest_ik`), one in Cartesian space (towards
x_T). Each control step both propose a desired point; eq. 3 picks the posture closest to both in
the weighted sense, compatible with the kinematics. The joint angles are clipped to the limits, the
hand position is recomputed by forward kinematics, and each VITE's velocity becomes the realised,
coherent displacement (Hersch's ReachingStep), so both VITEs always describe one consistent arm.

Weights, in SI so that every cost term is in m^2:
- W^theta = diag(L_i^2) (m^2/rad^2) with L_i the lever of joint i (how far a unit rotation moves
  the hand: upper arm + forearm for the shoulder, forearm for SHR and EB on HOAP-2);
- W^x = kappa * I, with kappa the dimensionless *Cartesian influence* (kappa = 1: a joint rotation
  and the hand displacement it causes cost the same).
Controllers (the five of D5.2's Figures 2 and 3):
- angular:    W^x = 0 (theta follows the joint VITE);
- cartesian:  W^theta = 0, the classical pseudo-inverse dtheta = J^+ dx_d (minimum norm);
- multimodal: eq. 3 with kappa;
- rest:       eq. 4, with W^r = rho * (d / d_ref)^2 * diag(L^2), d the hand-target distance, so
              the pull towards the rest posture theta_r vanishes at the target (d_ref defaults to
              the movement's start distance, so W^r = rho * L^2 at onset whatever the distance);
- adaptive:   eq. 5, w^x / w^theta_i = kappa * 1/2 (1 - cos(2 pi u_i)), u_i the joint's position in
              its range: joint i is controlled purely angularly at its limit (Hersch's UpdateWeights
              scales each joint's inverse weight by that factor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.fast_linalg import lstsq_solution
from devstages.control.ik import nearest_ik, track_ik
from devstages.control.vite import go_signal, vite_step
from devstages.kinematics import clip

CONTROLLERS = ("angular", "cartesian", "multimodal", "rest", "adaptive")


# --- the coherence step ---------------------------------------------------------------------

def coherence_step(jac, dtheta_d, dx_d, w_theta, w_x) -> np.ndarray:
    """D5.2 eq. 3: dtheta = (W^th + J^T W^x J)^-1 (J^T W^x dx_d + W^th dtheta_d), diagonal weights.

    W^x = 0 gives dtheta_d (pure angular). W^theta = 0 is degenerate for a redundant arm (the null
    space is free); it is resolved as the classical minimum-norm pseudo-inverse J^+ dx_d. Note the
    *limit* W^theta -> 0 is different: it is J^+ dx_d + (I - J^+ J) dtheta_d (the joint VITE keeps
    the null space), see `cartesian_limit_step`.
    """
    jac = np.asarray(jac, dtype=float)
    w_theta = _vector(w_theta, jac.shape[1])
    w_x = _vector(w_x, jac.shape[0])
    dtheta_d = np.asarray(dtheta_d, dtype=float)
    dx_d = np.asarray(dx_d, dtype=float)
    if not (w_x > 0).any():
        return dtheta_d.copy()
    if not (w_theta > 0).any():
        return np.linalg.pinv(jac) @ dx_d
    lhs = np.diag(w_theta) + jac.T @ (w_x[:, None] * jac)
    rhs = jac.T @ (w_x * dx_d) + w_theta * dtheta_d
    return lstsq_solution(lhs, rhs)


def _vector(w, n: int) -> np.ndarray:
    """np.broadcast_to(np.asarray(w, dtype=float), (n,)): a vector of n weights (read only)."""
    w = np.asarray(w, dtype=float)
    return w if w.shape == (n,) else np.broadcast_to(w, (n,))


def coherence_step_inverse(jac, dtheta_d, dx_d, wa, wc) -> np.ndarray:
    """Hersch's inverse-weight form of eq. 3 (matrix-inversion lemma), W_a = W^th^-1, W_c = W^x^-1:

        dtheta = dtheta_d + W_a J^T (J W_a J^T + W_c)^-1 (dx_d - J dtheta_d)

    A zero inverse weight wa_i means an infinite angular weight: joint i follows its VITE exactly.
    """
    jac = np.asarray(jac, dtype=float)
    wa = np.broadcast_to(np.asarray(wa, dtype=float), (jac.shape[1],))
    wc = np.broadcast_to(np.asarray(wc, dtype=float), (jac.shape[0],))
    dtheta_d = np.asarray(dtheta_d, dtype=float)
    residual = np.asarray(dx_d, dtype=float) - jac @ dtheta_d
    m = jac @ (wa[:, None] * jac.T) + np.diag(wc)
    return dtheta_d + wa * (jac.T @ np.linalg.lstsq(m, residual, rcond=None)[0])


def cartesian_limit_step(jac, dtheta_d, dx_d, w_theta=None) -> np.ndarray:
    """The limit W^theta = eps * W -> 0 of eq. 3: exact Cartesian tracking, with the joint VITE
    kept in the null space (W-weighted): dtheta_d + W^-1 J^T (J W^-1 J^T)^-1 (dx_d - J dtheta_d).
    Used by tests to check the limit; the `cartesian` controller is the pure pseudo-inverse."""
    jac = np.asarray(jac, dtype=float)
    wa = np.ones(jac.shape[1]) if w_theta is None else 1.0 / np.asarray(w_theta, dtype=float)
    return coherence_step_inverse(jac, dtheta_d, dx_d, wa, 0.0)


def rest_coherence_step(jac, dtheta_d, dx_d, w_theta, w_x, w_rest, theta, theta_rest) -> np.ndarray:
    """D5.2 eq. 4 linearised like eq. 3: the extra cost (theta+dtheta-theta_r)^T W^r (...) gives

    dtheta = (W^th + J^T W^x J + W^r)^-1 (J^T W^x dx_d + W^th dtheta_d + W^r (theta_r - theta)).
    """
    jac = np.asarray(jac, dtype=float)
    n, m = jac.shape[1], jac.shape[0]
    w_theta = np.broadcast_to(np.asarray(w_theta, dtype=float), (n,))
    w_x = np.broadcast_to(np.asarray(w_x, dtype=float), (m,))
    w_rest = np.broadcast_to(np.asarray(w_rest, dtype=float), (n,))
    lhs = np.diag(w_theta + w_rest) + jac.T @ (w_x[:, None] * jac)
    rhs = (jac.T @ (w_x * np.asarray(dx_d, dtype=float)) + w_theta * np.asarray(dtheta_d, float)
           + w_rest * (np.asarray(theta_rest, float) - np.asarray(theta, float)))
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]


def adaptive_factor(theta, lower, upper) -> np.ndarray:
    """Eq. 5's shape 1/2 (1 - cos(2 pi (theta - min)/(max - min))): 0 at either limit, 1 mid-range."""
    theta, lower, upper = (np.asarray(a, dtype=float) for a in (theta, lower, upper))
    u = np.clip((theta - lower) / np.maximum(upper - lower, 1e-12), 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(2.0 * np.pi * u))


def default_levers_m(chain) -> np.ndarray:
    """Per-joint lever: the length of the chain from joint i's origin to the tip at mid-range.

    A rough, robot-independent default; configs can give D5.2's values (HOAP-2: l1+l2 for the
    shoulder, l2 for SHR and EB).
    """
    q_mid = 0.5 * (np.asarray(chain.lower, float) + np.asarray(chain.upper, float))
    frames = chain.joint_frames(q_mid)
    points = [f[:3, 3] for f in frames]
    seg = [np.linalg.norm(points[i + 1] - points[i]) for i in range(len(points) - 1)]
    levers = np.array([sum(seg[i:]) for i in range(chain.n_joints)])
    return np.maximum(levers, 0.02)


# --- the controller -------------------------------------------------------------------------

@dataclass(frozen=True)
class ReachingGains:
    """Everything that defines one of the five controllers."""

    controller: str = "multimodal"  # one of CONTROLLERS
    alpha: float = 0.04  # VITE gains per control step (Hersch); alpha = 4 beta: critically damped
    beta: float = 0.01
    cartesian_influence: float = 1.0  # kappa (multimodal, rest; max ratio A for adaptive)
    rest_influence: float = 0.001  # rho (rest controller); >~0.005 can trap the hand short of the target
    rest_distance_scale_m: float = 0.0  # d_ref in W^r = rho (d/d_ref)^2 L^2; 0: the start distance
    go_ramp_steps: int = 0  # 0: no GO signal (a step of acceleration at onset)

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller {self.controller!r} not in {CONTROLLERS}")


class MultimodalReacher:
    """Reaching primitive on any KinematicChain-like arm (position, jacobian, lower, upper).

    Usage: `start(q_now, target)`, then `step()` once per control period, sending the returned
    joint command to the arm. `set_target` may be called at any time: the VITE states (and so the
    velocity) carry over, which is what keeps a target switch smooth (D5.2 Figure 5).
    """

    def __init__(self, chain, gains: ReachingGains, *, levers_m=None, rest_posture_rad=None,
                 ik_restarts: int = 8, rng: np.random.Generator | None = None) -> None:
        self.chain = chain
        self.gains = gains
        self.lower = np.asarray(chain.lower, dtype=float)
        self.upper = np.asarray(chain.upper, dtype=float)
        self.levers_m = (default_levers_m(chain) if levers_m is None
                         else np.asarray(levers_m, dtype=float))
        if self.levers_m.shape != self.lower.shape:
            raise ValueError("one lever per joint")
        self.rest_posture = (0.5 * (self.lower + self.upper) if rest_posture_rad is None
                             else np.asarray(rest_posture_rad, dtype=float))
        self.ik_restarts = ik_restarts
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.theta = 0.5 * (self.lower + self.upper)
        self.x = chain.position(self.theta)
        self.v_theta = np.zeros_like(self.theta)
        self.v_x = np.zeros(3)
        self.target = self.x.copy()
        self.theta_target = self.theta.copy()
        self.target_reachable = True
        self.steps = 0
        self.start_distance_m = 0.0

    # movement set-up
    def start(self, q_now, target_m) -> None:
        """A new movement from rest at posture q_now (restarts the GO ramp)."""
        self.theta = np.clip(np.asarray(q_now, dtype=float), self.lower, self.upper)
        self.x = self.chain.position(self.theta)
        self.v_theta = np.zeros_like(self.theta)
        self.v_x = np.zeros(3)
        self.steps = 0
        self._retarget(np.asarray(target_m, dtype=float), switch=True)
        self.start_distance_m = float(np.linalg.norm(self.target - self.x))

    def set_target(self, target_m, *, switch_tolerance_m: float = 0.01) -> None:
        """Change the target mid-movement: a small move tracks the joint target, a switch re-solves
        the IK from the current posture. Velocities are kept either way."""
        target = np.asarray(target_m, dtype=float)
        switch = np.linalg.norm(target - self.target) > switch_tolerance_m
        self._retarget(target, switch=switch)

    def _retarget(self, target: np.ndarray, switch: bool) -> None:
        self.target = target.copy()
        if switch:
            res = nearest_ik(self.chain, target, self.theta, restarts=self.ik_restarts,
                             rng=self.rng)
            self.theta_target, self.target_reachable = res.q, res.reachable
        else:
            self.theta_target = track_ik(self.chain, target, self.theta_target)

    # one control step
    def weights(self) -> dict[str, np.ndarray]:
        """The current W^theta, W^x, W^r (the adaptive controller as inverse weights wa, wc)."""
        g = self.gains
        lever_sq = self.levers_m ** 2
        if g.controller == "adaptive":
            return {"wa": adaptive_factor(self.theta, self.lower, self.upper) / lever_sq,
                    "wc": np.full(3, 1.0 / g.cartesian_influence)}
        w = {"w_theta": lever_sq, "w_x": np.full(3, g.cartesian_influence)}
        if g.controller == "angular":
            w["w_x"] = np.zeros(3)
        elif g.controller == "cartesian":
            w["w_theta"] = np.zeros_like(lever_sq)
        elif g.controller == "rest":
            d = np.linalg.norm(self.target - self.x)
            scale = g.rest_distance_scale_m if g.rest_distance_scale_m > 0 else self.start_distance_m
            go = go_signal(self.steps, g.go_ramp_steps)  # the GO signal gates the rest pull too
            w["w_rest"] = go * g.rest_influence * (d / max(scale, 1e-6)) ** 2 * lever_sq
        return w

    def step(self) -> np.ndarray:
        """Advance one control step; returns the joint command (rad, inside the limits)."""
        g = self.gains
        go = go_signal(self.steps, g.go_ramp_steps)
        theta_d, _ = vite_step(self.theta, self.v_theta, self.theta_target, g.alpha, g.beta, go)
        x_d, _ = vite_step(self.x, self.v_x, self.target, g.alpha, g.beta, go)
        theta_d = clip(theta_d, self.lower, self.upper)
        dtheta_d, dx_d = theta_d - self.theta, x_d - self.x
        w = self.weights()
        if g.controller == "angular":
            dtheta = dtheta_d
        else:
            jac = self.chain.jacobian(self.theta)
            if g.controller == "adaptive":
                dtheta = coherence_step_inverse(jac, dtheta_d, dx_d, w["wa"], w["wc"])
            elif g.controller == "rest":
                dtheta = rest_coherence_step(jac, dtheta_d, dx_d, w["w_theta"], w["w_x"],
                                             w["w_rest"], self.theta, self.rest_posture)
            else:
                dtheta = coherence_step(jac, dtheta_d, dx_d, w["w_theta"], w["w_x"])
        theta_new = clip(self.theta + dtheta, self.lower, self.upper)
        x_new = self.chain.position(theta_new)
        self.v_theta, self.v_x = theta_new - self.theta, x_new - self.x
        self.theta, self.x = theta_new, x_new
        self.steps += 1
        return theta_new.copy()

    @property
    def error_m(self) -> float:
        """Distance of the controller's (model) hand from the Cartesian target."""
        return float(np.linalg.norm(self.target - self.x))
