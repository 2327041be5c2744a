"""Uncalibrated visual servoing with a Broyden-estimated image Jacobian (D5.2 section 4.2).

The image Jacobian J relates arm joint changes dtheta to changes dy of the hand's image positions
(both eyes stacked: y = (u_left, v_left, u_right, v_right), px). It is never computed from a
camera or arm model: it is estimated online from the moves the arm makes (Jaegersand; Hosoda and
Asada), with D5.2's rank-one Broyden update

    J(t+1) = J(t) + alpha (dy - J(t) dtheta) dtheta^T / (dtheta^T dtheta)

and the hand is driven to the desired image position y* by the control law

    dtheta = g(J^+ (y* - y))

with g the convergence profile: `exponential` (a fixed fraction of the remaining error per step,
the error decays geometrically) or `linear` (a fixed step length until the remainder is shorter,
the error decays linearly). Steps are capped, so a poor early Jacobian cannot throw the arm.

`JacobianMemory` is the product that makes the servoing improve over time: the Jacobians refined
in earlier trials, keyed by where the target was (head fixation coordinates), so a new trial near
an old one starts from what the robot learned there instead of from scratch.

Pure numpy: testable without the simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

LAWS = ("exponential", "linear")


def broyden_update(jacobian, dtheta, dy, alpha: float = 0.5, *,
                   min_step: float = 1e-9) -> np.ndarray:
    """D5.2's Broyden update; a move shorter than `min_step` carries no information."""
    jacobian = np.asarray(jacobian, dtype=float)
    dtheta = np.asarray(dtheta, dtype=float).reshape(-1)
    dy = np.asarray(dy, dtype=float).reshape(-1)
    norm_sq = float(dtheta @ dtheta)
    if norm_sq < min_step ** 2 or not np.all(np.isfinite(dy)):
        return jacobian.copy()
    return jacobian + alpha * np.outer(dy - jacobian @ dtheta, dtheta) / norm_sq


def control_step(jacobian, error_px, *, law: str = "exponential", gain: float = 0.6,
                 speed: float = 0.05, max_step: float = 0.15, rcond: float = 0.005) -> np.ndarray:
    """dtheta = g(J^+ (y* - y)); `error_px` is y* - y.

    exponential: g(d) = gain * d.   linear: g(d) = d * min(1, speed / |d|) (constant step length
    `speed` until the remaining step is shorter). Both are capped at `max_step` (joint units).
    """
    if law not in LAWS:
        raise ValueError(f"law {law!r} not in {LAWS}")
    step = np.linalg.pinv(np.asarray(jacobian, dtype=float), rcond=rcond) @ np.asarray(
        error_px, dtype=float)
    norm = float(np.linalg.norm(step))
    if law == "exponential":
        step = gain * step
    elif norm > speed:
        step = step * (speed / norm)
    norm = float(np.linalg.norm(step))
    if norm > max_step:
        step = step * (max_step / norm)
    return step


def condition_number(jacobian) -> float:
    s = np.linalg.svd(np.asarray(jacobian, dtype=float), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def exploratory_jacobian(moves, responses) -> np.ndarray:
    """Least-squares J from a few exploratory moves (rows of dtheta) and image responses (rows
    of dy): J = argmin sum |dy - J dtheta|^2."""
    moves = np.atleast_2d(np.asarray(moves, dtype=float))
    responses = np.atleast_2d(np.asarray(responses, dtype=float))
    solution, *_ = np.linalg.lstsq(moves, responses, rcond=None)
    return solution.T


@dataclass
class BroydenServo:
    """One servo run: holds the current estimate and counts what it did."""

    jacobian: np.ndarray
    alpha: float = 0.5
    law: str = "exponential"
    gain: float = 0.6
    speed: float = 0.05
    max_step: float = 0.15
    updates: int = 0

    def __post_init__(self) -> None:
        self.jacobian = np.array(self.jacobian, dtype=float)
        if self.law not in LAWS:
            raise ValueError(f"law {self.law!r} not in {LAWS}")

    def command(self, error_px) -> np.ndarray:
        return control_step(self.jacobian, error_px, law=self.law, gain=self.gain,
                            speed=self.speed, max_step=self.max_step)

    def observe(self, dtheta, dy) -> None:
        before = self.jacobian
        self.jacobian = broyden_update(self.jacobian, dtheta, dy, self.alpha)
        self.updates += int(not np.array_equal(before, self.jacobian))

    @property
    def condition(self) -> float:
        return condition_number(self.jacobian)


class JacobianMemory:
    """The `image_jacobian` product: refined Jacobians keyed by head fixation coordinates.

    `recall(key)` returns the stored Jacobian nearest `key` if it lies within `radius` (the
    Jacobian changes with where the arm and the eyes are), else None. `store(key, J)` replaces
    an entry closer than `radius / 2` (a newer refinement of the same place), else appends.
    """

    kind = "image_jacobian"

    def __init__(self, radius: float = 0.12, joint_names: tuple[str, ...] = ()) -> None:
        self.radius = float(radius)
        self.joint_names = tuple(joint_names)
        self.keys = np.empty((0, 3))
        self.jacobians = np.empty((0, 4, 0))
        self.refinements = np.empty(0, dtype=int)

    def __len__(self) -> int:
        return len(self.keys)

    def _nearest(self, key) -> tuple[int, float]:
        if len(self.keys) == 0:
            return -1, float("inf")
        d = np.linalg.norm(self.keys - np.asarray(key, dtype=float), axis=1)
        i = int(np.argmin(d))
        return i, float(d[i])

    def recall(self, key) -> np.ndarray | None:
        i, d = self._nearest(key)
        return None if d > self.radius else self.jacobians[i].copy()

    def store(self, key, jacobian) -> None:
        jacobian = np.asarray(jacobian, dtype=float)
        if len(self.keys) and self.jacobians.shape[1:] != jacobian.shape:
            raise ValueError("all stored Jacobians must have one shape")
        i, d = self._nearest(key)
        if d <= self.radius / 2:
            self.jacobians[i] = jacobian
            self.refinements[i] += 1
            return
        self.keys = np.vstack([self.keys, np.asarray(key, dtype=float)[None]])
        stack = self.jacobians if len(self.jacobians) else np.empty((0,) + jacobian.shape)
        self.jacobians = np.concatenate([stack, jacobian[None]])
        self.refinements = np.append(self.refinements, 1)

    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        meta = {"kind": self.kind, "radius": self.radius, "joint_names": list(self.joint_names)}
        np.savez(path, meta=json.dumps(meta), keys=self.keys, jacobians=self.jacobians,
                 refinements=self.refinements)
        return path

    @classmethod
    def load(cls, path: Path) -> "JacobianMemory":
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            out = cls(float(meta["radius"]), tuple(meta["joint_names"]))
            out.keys = data["keys"].reshape(-1, 3)
            out.jacobians = data["jacobians"]
            out.refinements = data["refinements"].astype(int)
        return out
