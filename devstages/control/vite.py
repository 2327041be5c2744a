"""VITE (D5.2 eq. 1), the discrete per-control-step form of Hersch's code, with an optional GO
signal.

Eq. 1, r'' = alpha(-r' + beta(r_T - r)), is integrated with the time unit equal to one control
step (semi-implicit Euler, as in Hersch's ViteAngle/ViteCart):

    v <- v + alpha * (g * beta * (T - r) - v);   r_des <- r + v

so `alpha` and `beta` are dimensionless *per step* and the movement's duration in seconds is set by
the control period. The characteristic polynomial s^2 + alpha s + alpha beta has a double root when
alpha = 4 beta: critically damped, the position never overshoots the target.

`g` is the GO signal (Bullock & Grossberg): 1 without it, otherwise a smooth ramp from 0 to 1 over
`go_ramp_steps`. With g(0) = 0 the acceleration starts at zero instead of jumping to
alpha*beta*(T - r), which removes the onset jerk spike that grows like 1/dt (FACTS.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def go_signal(step: int, ramp_steps: int) -> float:
    """Smooth 0->1 ramp (cubic smoothstep: zero value and slope at onset); 1 if ramp_steps <= 0."""
    if ramp_steps <= 0:
        return 1.0
    s = min(max(step / ramp_steps, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def vite_step(position, velocity, target, alpha: float, beta: float, go: float = 1.0):
    """One VITE step: returns (desired position, its velocity) for the next control step."""
    position = np.asarray(position, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    new_velocity = velocity + alpha * (go * beta * (np.asarray(target, dtype=float) - position)
                                       - velocity)
    return position + new_velocity, new_velocity


@dataclass
class Vite:
    """A VITE attractor in any space; the caller may overwrite `position`/`velocity` after a step
    (the multimodal controller does: each VITE's state becomes the coherent, realised motion)."""

    position: np.ndarray
    target: np.ndarray
    alpha: float = 0.04
    beta: float = 0.01
    go_ramp_steps: int = 0
    velocity: np.ndarray | None = None
    steps: int = 0

    def __post_init__(self) -> None:
        self.position = np.array(self.position, dtype=float)
        self.target = np.array(self.target, dtype=float)
        if self.velocity is None:
            self.velocity = np.zeros_like(self.position)
        if not (0.0 < self.alpha <= 1.0 and 0.0 < self.beta <= 1.0):
            raise ValueError("VITE alpha and beta must lie in (0, 1] (per control step)")

    def desired(self) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position, velocity) for the next step, without changing the state."""
        go = go_signal(self.steps, self.go_ramp_steps)
        return vite_step(self.position, self.velocity, self.target, self.alpha, self.beta, go)

    def step(self) -> np.ndarray:
        """Advance the free VITE one step and return the new position."""
        self.position, self.velocity = self.desired()
        self.steps += 1
        return self.position

    def restart_go(self) -> None:
        """Restart the GO ramp (a new movement from rest)."""
        self.steps = 0
