"""Constant-velocity Kalman tracker of a 3-D target point (filterpy).

Smooth pursuit needs the target's velocity to aim where the target will be when a command takes
effect; `update(None)` coasts on the prediction through a short occlusion (FACTS: Tracking).
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter


def constant_velocity_filter(point_m, dt_s: float, measurement_std_m: float,
                             accel_std_m_s2: float, velocity_std_m_s: float) -> KalmanFilter:
    """A 3-D constant-velocity Kalman filter (state: position xyz, velocity xyz) started at rest
    at `point_m`; white-acceleration process noise."""
    dt = float(dt_s)
    kf = KalmanFilter(dim_x=6, dim_z=3)
    kf.F = np.eye(6)
    kf.F[:3, 3:] = dt * np.eye(3)
    kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
    kf.R = measurement_std_m ** 2 * np.eye(3)
    block = np.array([[dt ** 4 / 4, dt ** 3 / 2], [dt ** 3 / 2, dt ** 2]]) * accel_std_m_s2 ** 2
    kf.Q = np.kron(block, np.eye(3))
    kf.x = np.concatenate([np.asarray(point_m, float), np.zeros(3)]).reshape(6, 1)
    kf.P = np.diag([measurement_std_m ** 2] * 3 + [velocity_std_m_s ** 2] * 3)
    return kf


class PointTracker:
    """Tracks one point; a measurement farther than `reset_jump_m` from the prediction restarts it
    (a new trial's target is not the old target moving)."""

    def __init__(self, dt_s: float, *, measurement_std_m: float = 0.005,
                 accel_std_m_s2: float = 1.0, reset_jump_m: float = 0.08) -> None:
        self.dt_s = float(dt_s)
        self.measurement_std_m = measurement_std_m
        self.accel_std_m_s2 = accel_std_m_s2
        self.reset_jump_m = reset_jump_m
        self.kf: KalmanFilter | None = None
        self.misses = 0

    def _new_filter(self, point_m: np.ndarray) -> KalmanFilter:
        return constant_velocity_filter(point_m, self.dt_s, self.measurement_std_m,
                                        self.accel_std_m_s2, velocity_std_m_s=0.3)

    def reset(self) -> None:
        self.kf = None
        self.misses = 0

    @property
    def active(self) -> bool:
        return self.kf is not None

    def step(self, point_m: np.ndarray | None) -> None:
        """One control period: predict, then correct with the measured point (None: coast)."""
        if self.kf is None:
            if point_m is not None:
                self.kf = self._new_filter(np.asarray(point_m, float))
                self.misses = 0
            return
        self.kf.predict()
        if point_m is None:
            self.misses += 1
            return
        point_m = np.asarray(point_m, float)
        if np.linalg.norm(point_m - self.position_m) > self.reset_jump_m:
            self.kf = self._new_filter(point_m)
        else:
            self.kf.update(point_m.reshape(3, 1))
        self.misses = 0

    @property
    def position_m(self) -> np.ndarray:
        return self.kf.x[:3, 0].copy()

    @property
    def velocity_m_s(self) -> np.ndarray:
        return self.kf.x[3:, 0].copy()

    def predict_m(self, ahead_s: float) -> np.ndarray:
        return self.position_m + ahead_s * self.velocity_m_s
