"""Where the eyes' estimate of a fixated point really is, learned from the robot's own babbling.

The robot's head model may be slightly wrong (camera angles, principal point, joint origins):
a point triangulated with it is off by centimetres, growing with distance. Babbling gave it
pairs of (fixation coordinates believed from the head model, arm posture that put the hand
marker there); its arm's own forward kinematics of each posture says where the marker was in
the arm's frame, whose model error is a few millimetres. An affine correction of the fixation
coordinates (azimuth, elevation, vergence) fitted to those pairs absorbs the head's systematic
errors (constant angle offsets and gains are what a mis-mounted camera produces), and with a
ridge towards a pure offset it extrapolates beyond the babbled region.

Under an exact model the fit is the identity (within the fixation noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeadCalibration:
    """coords_corrected = coords + offset + gain @ (coords - centre)."""

    centre: np.ndarray  # (3,)
    offset: np.ndarray  # (3,)
    gain: np.ndarray  # (3, 3)
    residual_rad: float  # rms residual of the fit (all three coordinates)
    samples: int

    @classmethod
    def identity(cls) -> "HeadCalibration":
        return cls(np.zeros(3), np.zeros(3), np.zeros((3, 3)), float("nan"), 0)

    @classmethod
    def fit(cls, believed, observed, *, ridge: float = 1.0, min_samples: int = 12
            ) -> "HeadCalibration":
        """Least squares of observed - believed on (1, believed - centre), the gains shrunk by
        `ridge` (in units of the coordinates' variance times the sample count)."""
        b = np.asarray(believed, float).reshape(-1, 3)
        o = np.asarray(observed, float).reshape(-1, 3)
        keep = np.all(np.isfinite(b), axis=1) & np.all(np.isfinite(o), axis=1)
        b, o = b[keep], o[keep]
        if len(b) < min_samples:
            return cls.identity()
        centre = b.mean(axis=0)
        x = np.hstack([np.ones((len(b), 1)), b - centre])
        y = o - b
        reg = np.diag([0.0, *(ridge * len(b) * b.var(axis=0).mean() * np.ones(3))])
        coef = np.linalg.solve(x.T @ x + reg, x.T @ y)
        residual = float(np.sqrt(np.mean((x @ coef - y) ** 2)))
        return cls(centre, coef[0], coef[1:].T, residual, len(b))

    def apply(self, coords) -> np.ndarray:
        c = np.asarray(coords, float)
        return c + self.offset + (c - self.centre) @ self.gain.T


def babbled_marker_coords(arm_head_map, marker_chain) -> np.ndarray:
    """Fixation coordinates of where the robot's own arm model puts the marker for each babbled
    posture (its self-observation data, in the map's frame)."""
    from devstages.perception.reachability import chain_positions

    if arm_head_map.samples == 0:
        return np.empty((0, 3))
    postures = arm_head_map.synergy.posture(arm_head_map.arm_latents)
    points = chain_positions(marker_chain, postures, arm_head_map.synergy.joint_names)
    return arm_head_map.frame.coords(points)


def calibration_from_map(arm_head_map, marker_chain, **kwargs) -> HeadCalibration:
    """Fit the correction to the map's babbling pairs."""
    return HeadCalibration.fit(arm_head_map.head_coords,
                               babbled_marker_coords(arm_head_map, marker_chain), **kwargs)
