"""FixationCorrection recovers a known head-model error from self-observation pairs (no
simulator): a stereo head whose model has the eyes a few mm off (so the baseline is off by
several %) and turned by a few mrad believes it fixates points centimetres from where they are;
fitted on points within the hand's reach, the correction must also hold on the far table."""

import numpy as np

from devstages.learning.arm_head_map import FixationFrame
from devstages.perception.head_calibration import FixationCorrection

ORIGIN = np.array([0.0, 0.0, 1.0])
BASELINE_M = 0.068


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rotate_z(v, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)


def _rotate_pitch(v, angle):
    """Tilt about the eyes' common (y) axis."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[:, 0] + s * v[:, 2], v[:, 1], -s * v[:, 0] + c * v[:, 2]], axis=1)


def _closest_point(p1, d1, p2, d2):
    """Midpoint of the shortest segment between two rays (per row)."""
    w = p1 - p2
    a, b, c = (d1 * d1).sum(1), (d1 * d2).sum(1), (d2 * d2).sum(1)
    d, e = (d1 * w).sum(1), (d2 * w).sum(1)
    den = a * c - b * b
    s, t = (b * e - c * d) / den, (a * e - b * d) / den
    return 0.5 * (p1 + s[:, None] * d1 + p2 + t[:, None] * d2)


def _believed(true_points, eye_shift_m, pan_rad, tilt_rad):
    """Rays from the TRUE eyes through the true points, read by a model that puts the eyes
    `eye_shift_m` (2, 3) away and each ray turned by its pan/tilt offset."""
    eyes_true = ORIGIN + np.array([[0, BASELINE_M / 2, 0], [0, -BASELINE_M / 2, 0]])
    eyes_model = eyes_true + eye_shift_m
    rays = []
    for k in range(2):
        d = _unit(true_points - eyes_true[k])
        d = _rotate_pitch(_rotate_z(d, pan_rad[k]), tilt_rad[k])
        rays.append((np.broadcast_to(eyes_model[k], d.shape), d))
    return _closest_point(*rays[0], *rays[1])


def _points(rng, n, lo_m, hi_m):
    az = rng.uniform(-0.6, 0.2, n)
    el = rng.uniform(-0.9, -0.3, n)
    dist = rng.uniform(lo_m, hi_m, n)
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    return ORIGIN + dist[:, None] * d


ERROR = dict(eye_shift_m=np.array([[0.001, 0.002, -0.001], [-0.002, -0.002, 0.001]]),
             pan_rad=np.array([0.004, -0.003]), tilt_rad=np.array([0.003, 0.002]))


def test_correction_recovers_an_injected_baseline_and_pan_error_beyond_the_hands_reach():
    rng = np.random.default_rng(0)
    frame = FixationFrame(tuple(ORIGIN), BASELINE_M)
    near = _points(rng, 200, 0.15, 0.36)  # where the hand can go
    believed = _believed(near, **ERROR)
    arm = near + rng.normal(0.0, 0.002, near.shape)  # the arm model: a few mm
    arm[:10] += rng.normal(0.0, 0.05, (10, 3))  # a few mis-foveated looks
    correction = FixationCorrection.fit(frame, believed, arm)
    far = _points(rng, 200, 0.45, 0.7)  # the far table: never touched
    far_believed = _believed(far, **ERROR)
    raw_cm = 100 * np.linalg.norm(far_believed - far, axis=1).mean()
    fixed_cm = 100 * np.linalg.norm(correction.apply(far_believed) - far, axis=1).mean()
    assert raw_cm > 3.0  # the injected error matters: several cm at 0.45-0.7 m
    assert fixed_cm < 0.3 * raw_cm and fixed_cm < 1.0, (raw_cm, fixed_cm)
    # the baseline error (eyes 4 mm further apart than modelled in y) is a vergence scale
    assert correction.params[2] > 0.02
    assert correction.residual_m < correction.residual_before_m


def test_correction_is_near_identity_for_an_exact_head_model():
    rng = np.random.default_rng(1)
    frame = FixationFrame(tuple(ORIGIN), BASELINE_M)
    near = _points(rng, 200, 0.15, 0.36)
    correction = FixationCorrection.fit(frame, near, near + rng.normal(0.0, 0.002, near.shape))
    far = _points(rng, 100, 0.45, 0.7)
    moved_cm = 100 * np.linalg.norm(correction.apply(far) - far, axis=1).mean()
    assert moved_cm < 0.5, moved_cm


def test_too_few_samples_give_the_identity():
    frame = FixationFrame(tuple(ORIGIN), BASELINE_M)
    pts = _points(np.random.default_rng(2), 5, 0.2, 0.3)
    correction = FixationCorrection.fit(frame, pts, pts + 0.01)
    assert correction.samples == 0
    np.testing.assert_allclose(correction.apply(pts), pts)
