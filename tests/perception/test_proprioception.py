"""JointEstimator: encoder noise averaged out with the commands sent, without being told the
noise level, and never stuck when the servo is still moving."""

import numpy as np
import pytest

from devstages.perception.proprioception import JointEstimator

PERIOD_S = 0.04
VMAX = np.array([2.0, 6.0, 6.0])


def _servo(true, command, elapsed_s):
    """The joints move to the command at the speed limit (what the world's servos do)."""
    return true + np.clip(command - true, -VMAX * elapsed_s, VMAX * elapsed_s)


def _run(noise_std, steps=300, saccade_every=30, seed=0):
    rng = np.random.default_rng(seed)
    est = JointEstimator(VMAX)
    true = np.zeros(3)
    command = true.copy()
    est_err, raw_err = [], []
    for k in range(steps):
        reading = true + rng.normal(0.0, noise_std, 3)
        q = est.update(reading, command, PERIOD_S)
        if k >= 20:
            est_err.append(q - true)
            raw_err.append(reading - true)
        jump = 0.2 if k % saccade_every == 0 else 0.002  # fixation: small corrections
        command = np.clip(true + rng.normal(0.0, jump, 3), -1.0, 1.0)
        true = _servo(true, command, PERIOD_S)
    rms = lambda e: float(np.sqrt(np.mean(np.square(e))))  # noqa: E731
    return est, rms(est_err), rms(raw_err)


@pytest.mark.parametrize("noise_std", [0.002, 0.005, 0.01])
def test_noise_is_averaged_out_and_estimated(noise_std):
    est, est_rms, raw_rms = _run(noise_std)
    assert est_rms < 0.4 * raw_rms
    assert est.noise_std_rad == pytest.approx(noise_std, rel=0.3)  # learned, not told


def test_clean_encoders_give_the_reading_itself():
    est, est_rms, _ = _run(0.0)
    assert est_rms < 1e-9 and est.noise_std_rad < 1e-9


def test_a_move_beyond_the_speed_limit_is_followed_not_averaged_away():
    """The neck (2 rad/s) covers 0.08 rad per period: after a 0.5 rad command the estimate must
    follow the readings as the joint travels, not hold the old posture."""
    rng = np.random.default_rng(1)
    est = JointEstimator(VMAX)
    true, command = np.zeros(3), np.zeros(3)
    for _ in range(40):  # settle, learn the noise
        est.update(true + rng.normal(0, 0.005, 3), command, PERIOD_S)
    command = np.array([0.5, 0.0, 0.0])
    errors = []
    for _ in range(10):
        true = _servo(true, command, PERIOD_S)
        errors.append(abs(est.update(true + rng.normal(0, 0.005, 3), command, PERIOD_S)[0]
                          - true[0]))
    assert max(errors) < 0.02  # within a few noise std of the moving joint at every step
    assert errors[-1] < 0.005



def test_the_noise_window_median_is_np_median_of_the_last_readings():
    from collections import deque

    from devstages.perception.proprioception import _MedianWindow

    rng = np.random.default_rng(0)
    for size in (1, 2, 7, 96):
        window, plain = _MedianWindow(size), deque(maxlen=size)
        for step in range(400):
            values = np.maximum(rng.normal(size=int(rng.integers(1, 4))) ** 3, 0.0)
            if step % 97 == 5:
                values[0] = np.nan  # a NaN makes the median NaN until it leaves the window
            window.extend(values.tolist())
            plain.extend(values.tolist())
            want, got = float(np.median(plain)), window.median()
            assert len(window) == len(plain)
            assert got == want or (np.isnan(got) and np.isnan(want))
