"""Smoothness of a sampled hand trajectory: integral of squared jerk, path ratio, min-jerk bound.

The integral of squared jerk (ISJ) is what D5.2 uses to rank its controllers (Figure 4). On a
sampled trajectory it depends on the sampling step: a step of acceleration (VITE's onset, a target
switch) gives one jerk sample of size da/dt, so its contribution grows like 1/dt (FACTS.md).
Always compare ISJ values computed at the same, stated `dt_s` with the same onset handling.

Onset handling here: the trajectory is assumed at rest before its first sample and after its last
(both ends are padded with copies), so a movement that starts or stops abruptly is charged for it.
"""

from __future__ import annotations

import numpy as np


def moving_average(positions, window: int) -> np.ndarray:
    """Centred moving average over `window` samples (odd; 1 = no filtering), ends edge-padded."""
    p = np.asarray(positions, dtype=float)
    if window <= 1:
        return p.copy()
    if window % 2 == 0:
        raise ValueError("use an odd window so the filter has no delay")
    half = window // 2
    padded = np.concatenate([np.repeat(p[:1], half, axis=0), p, np.repeat(p[-1:], half, axis=0)])
    kernel = np.ones(window) / window
    return np.stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(p.shape[1])],
                    axis=1)


def jerk(positions, dt_s: float, *, pad_at_rest: bool = True) -> np.ndarray:
    """Third finite difference / dt^3 of (N, d) positions (m/s^3); one row per triple of steps."""
    p = np.asarray(positions, dtype=float)
    if p.ndim == 1:
        p = p[:, None]
    if pad_at_rest:
        p = np.concatenate([np.repeat(p[:1], 3, axis=0), p, np.repeat(p[-1:], 3, axis=0)])
    return np.diff(p, n=3, axis=0) / dt_s ** 3


def integral_squared_jerk(positions, dt_s: float, *, pad_at_rest: bool = True,
                          filter_window: int = 1) -> float:
    """ISJ = sum |x'''|^2 dt (m^2/s^5) of positions sampled every dt_s."""
    p = moving_average(positions, filter_window) if filter_window > 1 else positions
    j = jerk(p, dt_s, pad_at_rest=pad_at_rest)
    return float(np.sum(j * j) * dt_s)


def path_length_m(positions) -> float:
    """Length of the polyline through the samples."""
    p = np.asarray(positions, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def path_ratio(positions) -> float:
    """Path length over the straight distance from the first to the last sample (1 = straight)."""
    p = np.asarray(positions, dtype=float)
    straight = float(np.linalg.norm(p[-1] - p[0]))
    return path_length_m(p) / straight if straight > 0 else float("nan")


def minimum_jerk_isj(distance_m: float, duration_s: float) -> float:
    """Flash & Hogan bound: a minimum-jerk move of D in T has ISJ = 720 D^2 / T^5."""
    return 720.0 * distance_m ** 2 / duration_s ** 5


def minimum_jerk_ratio(positions, dt_s: float, *, filter_window: int = 1) -> float:
    """ISJ of the whole sampled window over the Flash & Hogan bound for the same window.

    Both use the same interval: the ISJ integrates every sample (at rest before and after, as
    `integral_squared_jerk`), D = |x[-1] - x[0]| and T = (N - 1) dt. Any movement that starts and
    ends at rest and covers D in T has ISJ >= 720 D^2 / T^5, so the ratio is >= 1 (up to sampling),
    and exactly 1 for a minimum-jerk movement that takes the whole window.
    """
    p = np.asarray(positions, dtype=float)
    isj = integral_squared_jerk(p, dt_s, filter_window=filter_window)
    distance = float(np.linalg.norm(p[-1] - p[0]))
    return isj / minimum_jerk_isj(max(distance, 1e-9), (len(p) - 1) * dt_s)


def onset_peak_jerk(positions, dt_s: float, samples: int) -> float:
    """Peak |jerk| (m/s^3) over every third difference that involves the first `samples` samples.

    The jerk is taken over the whole trajectory (at rest before its first sample) and then sliced:
    jerk row k uses samples k-3..k, so rows 0..samples+2 are the ones touching the onset window.
    Cutting the positions first and padding the cut "at rest" would invent a sudden stop at the
    end of the window, and that invented stop would be the peak.
    """
    p = np.asarray(positions, dtype=float)
    j = jerk(p, dt_s)[:min(samples + 3, len(p))]  # row len(p) and later use the end padding
    return float(np.linalg.norm(j, axis=1).max())


def minimum_jerk_trajectory(start, end, duration_s: float, dt_s: float) -> np.ndarray:
    """Samples of x(t) = x0 + (x1 - x0)(10 s^3 - 15 s^4 + 6 s^5), s = t/T, t = 0, dt, ..., T."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    n = int(round(duration_s / dt_s))
    s = np.arange(n + 1) / n
    shape = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    return start[None, :] + shape[:, None] * (end - start)[None, :]


def velocity_jump(velocities, switch_step: int, window_steps: int = 4) -> tuple[float, float]:
    """How much a target switch at `switch_step` changes a velocity trace in one step.

    `velocities` is (N, n), one row per control step. The change dv[i] = |v[i+1] - v[i]| is taken
    over `window_steps` steps from switch_step - 1; returns (its largest value over the largest
    change elsewhere in the trace, the same over the median change while moving, i.e. while the
    speed exceeds 10 % of its peak). A continuous velocity with an acceleration kink gives about 1
    against the first reference; a velocity step gives many times more.
    """
    v = np.asarray(velocities, dtype=float)
    dv = np.linalg.norm(np.diff(v, axis=0), axis=1)
    window = np.zeros(dv.size, dtype=bool)
    window[max(switch_step - 1, 0):switch_step - 1 + window_steps] = True
    at_switch = float(dv[window].max())
    outside = dv[~window]
    speed = np.linalg.norm(v, axis=1)[1:]
    moving = (speed > 0.1 * speed.max()) & ~window
    typical = float(np.median(dv[moving])) if moving.any() else float(np.median(outside))
    return at_switch / max(float(outside.max()), 1e-12), at_switch / max(typical, 1e-12)
