"""Where the eyes' estimate of a fixated point really is, learned from looking at the own hand.

The robot's head model may be slightly wrong (camera mountings, principal points, joint
origins): a point triangulated with it is off by centimetres, growing with distance, and the
error depends on where the head points. Its arm model is much better (a few mm at the hand), and
the robot can put its hand where it likes (the arm-head map) and foveate the hand marker. Each
such look gives the head joints at fixation and the marker's position by the arm's forward
kinematics. Constant offsets of the head's joint readings (neck and eyes) fitted to those pairs
absorb the dominant errors: a camera turned on its mount, or a principal point off by a pixel,
is a constant offset of that eye's pan and tilt. Being physical, the correction holds where the
hand cannot go (the far table), unlike a fit in fixation coordinates, which does not extrapolate.

Under an exact model the fitted offsets are zero within the fixation noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeadCalibration:
    """q_true ~ q_read + offset, per head joint (neck joints first, then eye joints)."""

    neck_offset_rad: np.ndarray
    eyes_offset_rad: np.ndarray
    residual_m: float  # rms 3-D residual of the fit
    residual_before_m: float  # ... without the offsets
    samples: int

    @classmethod
    def identity(cls, n_neck: int, n_eyes: int) -> "HeadCalibration":
        return cls(np.zeros(n_neck), np.zeros(n_eyes), float("nan"), float("nan"), 0)

    def neck(self, q_neck) -> np.ndarray:
        return np.asarray(q_neck, float) + self.neck_offset_rad

    def eyes(self, q_eyes) -> np.ndarray:
        return np.asarray(q_eyes, float) + self.eyes_offset_rad

    @classmethod
    def fit(cls, head, necks, eyes, targets_m, *, prior_rad: float = 0.03,
            iterations: int = 8, min_samples: int = 4) -> "HeadCalibration":
        """Gauss-Newton on the offsets b minimising sum |fixation(q + b) - target|^2 plus a
        weak prior |b / prior_rad|^2 (metres against radians: 1 cm per prior_rad)."""
        necks, eyes = np.atleast_2d(necks), np.atleast_2d(eyes)
        targets = np.atleast_2d(np.asarray(targets_m, float))
        n_neck, n_eyes = necks.shape[1], eyes.shape[1]
        if len(targets) < min_samples:
            return cls.identity(n_neck, n_eyes)

        def residuals(b):
            out = [head.fixation(qn + b[:n_neck], qe + b[n_neck:]).point_m - t
                   for qn, qe, t in zip(necks, eyes, targets)]
            return np.concatenate(out + [0.01 * b / prior_rad])

        b = np.zeros(n_neck + n_eyes)
        r = residuals(b)
        before = float(np.sqrt(np.mean((r[:-len(b)] ** 2).reshape(-1, 3).sum(axis=1))))
        for _ in range(iterations):
            jac = np.empty((len(r), len(b)))
            for j in range(len(b)):
                db = b.copy()
                db[j] += 1e-5
                jac[:, j] = (residuals(db) - r) / 1e-5
            step = np.linalg.lstsq(jac, -r, rcond=None)[0]
            b = b + step
            r = residuals(b)
            if np.max(np.abs(step)) < 1e-6:
                break
        after = float(np.sqrt(np.mean((r[:-len(b)] ** 2).reshape(-1, 3).sum(axis=1))))
        return cls(b[:n_neck], b[n_neck:], after, before, len(targets))
