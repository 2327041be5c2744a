"""Joint angles from noisy encoders and the robot's own commands (an efference copy).

A position servo goes where it was commanded: at up to the joint's speed limit, then the last
bit (a few per cent of the move) within one control period; it then holds. So the offset
between a joint and its command is predictable, and once the servo has settled, every reading
is the same angle plus encoder noise: averaging them is what removes the noise. Each joint's
offset is a one-dimensional Kalman state. Predict: the servo closes the offset at the speed
limit; a new command step, or a large remaining offset, makes it uncertain by what the servo may
not have covered. Correct: the reading minus the command is the offset plus encoder noise.

The encoder noise is not told to the robot: its variance is estimated online from the same
readings, robustly (the median of the squared innovations in excess of the predicted variance,
over a window), so a fast move does not inflate it. Clean encoders give a near-zero noise
estimate, and the estimate is then the reading itself.
"""

from __future__ import annotations

from collections import deque

import numpy as np

_CHI2_1_MEDIAN = 0.4549  # median of a squared standard normal


class JointEstimator:
    """Filters one joint group; `update(reading, command, elapsed_s)` returns the estimate."""

    def __init__(self, max_velocity_rad_s, *, lag_frac: float = 0.05, drift_rad: float = 1e-5,
                 window: int = 96, min_samples: int = 8) -> None:
        self.max_velocity_rad_s = np.asarray(max_velocity_rad_s, float)
        self.lag_frac = float(lag_frac)
        self.drift_rad = float(drift_rad)
        self.min_samples = int(min_samples)
        self._excess: deque[float] = deque(maxlen=int(window))
        self._offset: np.ndarray | None = None
        self._var: np.ndarray | None = None
        self._command: np.ndarray | None = None
        self.estimate_rad: np.ndarray | None = None

    @property
    def noise_std_rad(self) -> float:
        """The encoder noise estimated so far (NaN before `min_samples` readings)."""
        if len(self._excess) < self.min_samples:
            return float("nan")
        return float(np.sqrt(np.median(self._excess) / _CHI2_1_MEDIAN))

    def update(self, reading, command, elapsed_s: float) -> np.ndarray:
        """Fold in one reading of the group (rad) taken `elapsed_s` after the previous one,
        with the group's current command; returns the estimated joint angles."""
        reading = np.asarray(reading, float)
        command = np.asarray(command, float)
        measured = reading - command
        if self._offset is None:  # first reading: nothing to predict it from
            self._offset = measured.copy()
            self._var = np.full(measured.shape, np.inf)
        else:
            # the offset to the NEW command, as the servo closes it at its speed limit
            offset = self._offset + (self._command - command)
            reach = self.max_velocity_rad_s * max(float(elapsed_s), 0.0)
            remaining = np.sign(offset) * np.maximum(np.abs(offset) - reach, 0.0)
            unsure = np.abs(remaining) + self.lag_frac * np.abs(offset)
            prior_var = self._var + unsure ** 2 + self.drift_rad ** 2
            # where the servo has certainly arrived, the old offset's own uncertainty stays
            self._offset = np.where(np.abs(offset) > 0, remaining, self._offset)
            innovation = measured - self._offset
            finite = np.isfinite(prior_var)
            # without an estimate yet the old offset was the last reading: twice the noise
            excess = np.where(finite, innovation ** 2 - np.where(finite, prior_var, 0.0),
                              0.5 * innovation ** 2 - unsure ** 2)
            self._excess.extend(np.maximum(excess, 0.0).tolist())
            noise_var = self.noise_std_rad ** 2
            if np.isfinite(noise_var):
                prior = np.where(finite, prior_var, 0.0)
                gain = np.where(finite, prior / (prior + noise_var + 1e-30), 1.0)
                self._var = np.where(finite, (1.0 - gain) * prior, noise_var)
            else:  # noise not estimated yet: take the reading as it is
                gain = np.ones_like(measured)
                self._var = np.full(measured.shape, np.inf)
            self._offset = self._offset + gain * innovation
        self._command = command.copy()
        self.estimate_rad = command + self._offset
        return self.estimate_rad.copy()
