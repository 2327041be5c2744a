"""Inverse kinematics for the joint-space VITE target: inside the joint limits, nearest the posture.

D5.2's joint VITE needs a joint-space target theta_T with K(theta_T) = x_T. A redundant arm has
a whole manifold of such postures; like Hersch's FindNearestPosition we take the one nearest the
current posture (Euclidean in joint space), subject to the joint limits:

    min ||q - q_now||^2   s.t.  K(q) = x_T,  lower <= q <= upper

solved by projected damped least squares (to get onto the manifold from q_now) followed by SLSQP
(to slide along it towards q_now), with seeded random restarts when the first attempt fails.
Works for any KinematicChain-like object (position, jacobian, lower, upper).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize


@dataclass(frozen=True)
class IkResult:
    q: np.ndarray  # (n,) rad, inside the limits
    error_m: float  # |K(q) - target|
    reachable: bool  # error_m <= tolerance


def _limits(chain) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(chain.lower, dtype=float), np.asarray(chain.upper, dtype=float)


def dls_solve(chain, target_m, q_start, *, iterations: int = 100, damping_m: float = 0.01,
              tolerance_m: float = 1e-5, null_gain: float = 0.0, q_rest=None) -> np.ndarray:
    """Projected damped-least-squares: q moves to K(q) = target, clipped to the limits each step.

    `null_gain` > 0 also pulls q towards `q_rest` (default q_start) in the Jacobian's null space.
    """
    lower, upper = _limits(chain)
    target = np.asarray(target_m, dtype=float)
    q = np.clip(np.asarray(q_start, dtype=float), lower, upper)
    q_rest = q.copy() if q_rest is None else np.asarray(q_rest, dtype=float)
    n = q.size
    for _ in range(iterations):
        err = target - chain.position(q)
        if np.linalg.norm(err) < tolerance_m:
            break
        jac = chain.jacobian(q)
        jjt = jac @ jac.T + damping_m ** 2 * np.eye(jac.shape[0])
        dq = jac.T @ np.linalg.solve(jjt, err)
        if null_gain > 0.0:
            j_pinv = jac.T @ np.linalg.solve(jjt, np.eye(jac.shape[0]))
            dq += null_gain * (np.eye(n) - j_pinv @ jac) @ (q_rest - q)
        step = np.linalg.norm(dq)
        if step > 0.3:  # rad: keep the linearisation honest
            dq *= 0.3 / step
        q = np.clip(q + dq, lower, upper)
    return q


def nearest_ik(chain, target_m, q_now, *, tolerance_m: float = 1e-3, restarts: int = 8,
               rng: np.random.Generator | None = None) -> IkResult:
    """The posture inside the limits that reaches `target_m` and is nearest `q_now`.

    If no restart reaches the target within `tolerance_m`, returns the posture found that comes
    closest to it (reachable=False), so a caller can still point the arm towards it.
    """
    lower, upper = _limits(chain)
    target = np.asarray(target_m, dtype=float)
    q_now = np.clip(np.asarray(q_now, dtype=float), lower, upper)
    rng = rng if rng is not None else np.random.default_rng(0)

    def refine(q0: np.ndarray) -> np.ndarray:
        res = minimize(
            lambda q: 0.5 * float(np.sum((q - q_now) ** 2)), q0, jac=lambda q: q - q_now,
            method="SLSQP", bounds=list(zip(lower, upper)),
            constraints=[{"type": "eq", "fun": lambda q: chain.position(q) - target,
                          "jac": lambda q: chain.jacobian(q)}],
            options={"maxiter": 100, "ftol": 1e-10})
        q = np.clip(res.x, lower, upper)
        # polish onto the manifold (SLSQP stops at its own constraint tolerance)
        return dls_solve(chain, target, q, iterations=10, damping_m=1e-3, tolerance_m=1e-7)

    best_feasible: np.ndarray | None = None
    best_cost = np.inf
    closest_q, closest_err = q_now, np.linalg.norm(chain.position(q_now) - target)
    seeds = [q_now] + [rng.uniform(lower, upper) for _ in range(restarts)]
    for k, seed in enumerate(seeds):
        q = dls_solve(chain, target, seed, iterations=150)
        err = np.linalg.norm(chain.position(q) - target)
        if err < closest_err:
            closest_q, closest_err = q, err
        if err > 10 * tolerance_m:
            continue
        q = refine(q)
        err = np.linalg.norm(chain.position(q) - target)
        if err <= tolerance_m:
            cost = float(np.sum((q - q_now) ** 2))
            if cost < best_cost:
                best_feasible, best_cost = q, cost
        if best_feasible is not None and k >= 2:
            break  # the first seed plus a couple of restarts is enough to pick the nearest branch
    if best_feasible is not None:
        err = float(np.linalg.norm(chain.position(best_feasible) - target))
        return IkResult(best_feasible, err, True)
    return IkResult(closest_q, float(closest_err), bool(closest_err <= tolerance_m))


def track_ik(chain, target_m, q_target_prev, *, iterations: int = 5) -> np.ndarray:
    """Cheap update of a joint target for a target that moves a little (warm-started DLS)."""
    return dls_solve(chain, target_m, q_target_prev, iterations=iterations, damping_m=0.005)
