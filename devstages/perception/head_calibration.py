"""Where the eyes' estimate of a fixated point really is, learned from looking at the own hand.

The robot's head model may be slightly wrong (camera mountings, principal points, joint
origins): a point triangulated with it is off by centimetres, growing with distance, and the
error depends on where the head points. Its arm model is much better (a few mm at the hand), and
the robot can put its hand where it likes (the arm-head map) and foveate the hand marker. Each
such look gives the head joints at fixation and the marker's position by the arm's forward
kinematics. Constant offsets of the head's joint readings (neck and eyes) fitted to those pairs
absorb the dominant errors: a camera turned on its mount, or a principal point off by a pixel,
is a constant offset of that eye's pan and tilt. They cannot express a wrong eye baseline (a
depth scale error), so fitted near the hand they extrapolate badly to the far table.

Under an exact model the fitted offsets are zero within the fixation noise.

`FixationCorrection` (below) is the default calibration: fitted to every babbled (head, arm)
pair of the arm-head map at no image cost, it can express a wrong eye baseline, which the
joint-reading offsets cannot.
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


FIXATION_PARAMS = ("azimuth_offset_rad", "elevation_offset_rad", "vergence_scale",
                   "vergence_offset_rad", "origin_dx_m", "origin_dy_m", "origin_dz_m")


@dataclass(frozen=True)
class FixationCorrection:
    """Where a point the head model believes it fixates really is, in fixation coordinates.

    A wrong stereo geometry (eye positions a few mm off, so the baseline is off by a few % of
    68 mm; eyes turned on their mounts; principal points a pixel off) shows up in the fixation
    coordinates (azimuth, elevation, vergence) of the believed point as: constant azimuth and
    elevation offsets, a vergence that is off by a constant (pan offsets of the eyes) AND by a
    factor (the baseline: depth = baseline / vergence, so a baseline error is a depth SCALE
    error, 3-4 cm at 0.6 m), and a shifted cyclopean origin. Seven parameters, physically
    shaped: fitted where the hand can go (up to ~0.35 m away), they hold on the far table,
    which joint-reading offsets alone cannot (they cannot express a baseline error).
    Identity (all zero) for an exact head model.
    """

    frame: object  # FixationFrame (origin_m, baseline_m, coords, point)
    params: np.ndarray  # FIXATION_PARAMS
    residual_m: float  # rms 3-D residual of the fit over its samples
    residual_before_m: float  # ... without the correction
    samples: int

    @classmethod
    def identity(cls, frame) -> "FixationCorrection":
        return cls(frame, np.zeros(len(FIXATION_PARAMS)), float("nan"), float("nan"), 0)

    def apply(self, points_m) -> np.ndarray:
        """Corrected 3-D point(s) for believed point(s) (n, 3) or (3,)."""
        pts = np.atleast_2d(np.asarray(points_m, float))
        out = _corrected(self.frame, self.params, pts)
        return out[0] if np.ndim(points_m) == 1 else out

    def as_dict(self) -> dict:
        """The log's fixation_correction message (fields: fields())."""
        return {**{k: float(v) for k, v in zip(FIXATION_PARAMS, self.params)},
                "residual_m": self.residual_m, "residual_before_m": self.residual_before_m,
                "samples": self.samples}

    @staticmethod
    def fields() -> dict:
        """as_dict's fields, declared for the log (residuals absent for the identity)."""
        return {**{k: "number" for k in FIXATION_PARAMS}, "residual_m?": "number",
                "residual_before_m?": "number", "samples": "integer"}

    @classmethod
    def fit(cls, frame, believed_m, targets_m, *, min_samples: int = 20,
            robust_scale_m: float = 0.01, prior_weight: float = 1e-5) -> "FixationCorrection":
        """Robust least squares (soft L1 at `robust_scale_m`: a mis-foveated look does not pull
        the fit) of believed points onto where the arm model says they were. A weak prior
        (0.01 mm of rms residual per 0.01 rad / 1 % / 1 cm) keeps an ill-conditioned set near zero."""
        from scipy.optimize import least_squares

        believed = np.atleast_2d(np.asarray(believed_m, float))
        targets = np.atleast_2d(np.asarray(targets_m, float))
        ok = np.all(np.isfinite(believed), axis=1) & np.all(np.isfinite(targets), axis=1)
        believed, targets = believed[ok], targets[ok]
        if len(believed) < min_samples:
            return cls.identity(frame)
        prior_scale = np.array([0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01])

        def residuals(x):
            r = (_corrected(frame, x, believed) - targets).ravel() / np.sqrt(len(believed))
            return np.concatenate([r, prior_weight * x / prior_scale])

        x0 = np.zeros(len(FIXATION_PARAMS))
        sol = least_squares(residuals, x0, loss="soft_l1",
                            f_scale=robust_scale_m / np.sqrt(len(believed)))

        def rms(x):
            return float(np.sqrt(np.mean(np.sum((_corrected(frame, x, believed) - targets) ** 2,
                                                axis=1))))

        return cls(frame, sol.x, rms(sol.x), rms(x0), len(believed))


def _corrected(frame, x, points_m: np.ndarray) -> np.ndarray:
    coords = frame.coords(points_m)
    fixed = np.stack([coords[:, 0] + x[0], coords[:, 1] + x[1],
                      np.maximum(coords[:, 2] * (1.0 + x[2]) + x[3], 1e-4)], axis=1)
    return frame.point(fixed) + x[4:7]


def correction_from_babbling(arm_head_map, marker_chain) -> FixationCorrection:
    """The correction from the arm-head map's babbled pairs: the head model's believed marker
    point at each babbled posture, and where the robot's own arm chain puts the marker there.
    No extra images; any stage holding 3-D points from the head model can refit it (~0.1 s)."""
    from devstages.perception.reachability import chain_positions

    believed = arm_head_map.frame.point(arm_head_map.head_coords)
    postures = arm_head_map.synergy.posture(arm_head_map.arm_latents)
    marker = chain_positions(marker_chain, postures, arm_head_map.synergy.joint_names)
    return FixationCorrection.fit(arm_head_map.frame, believed, marker)
