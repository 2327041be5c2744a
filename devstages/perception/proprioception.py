"""Joint angles from noisy encoders and the robot's own commands (an efference copy).

A position servo goes where it was commanded: at up to the joint's speed limit, then the last
bit (a few per cent of the move) within a few hundredths of a second; it then holds. So the
offset between a joint and its command is predictable, and once the servo has settled, every
reading is the same angle plus encoder noise: averaging them is what removes the noise. Each
joint's offset is a one-dimensional Kalman state. Predict: the servo closes the offset at the
speed limit; a move makes it uncertain by what the servo may not have covered (the part beyond
the speed limit, plus `lag_frac` of the move decaying with time constant `settle_s` once the
speed limit would have covered it). Correct: the reading minus the command is the offset plus
encoder noise. A reading more than `outlier_sigmas` outside the prediction (a joint pushed or
blocked) restarts that joint from the reading. Limitation: the filter assumes the servo reaches
its command; a joint held off it by less than that (an arm resting on the table) is believed at
its command. The head, which touches nothing, is where it is used.

The encoder noise is not told to the robot: its variance is estimated online from the same
readings, robustly (the median of the squared innovations in excess of the predicted variance,
over a window), so a fast move does not inflate it. Clean encoders give a near-zero noise
estimate, and the estimate is then the reading itself.
"""

from __future__ import annotations

import bisect
import math
from collections import deque

import numpy as np

_CHI2_1_MEDIAN = 0.4549  # median of a squared standard normal


class _MedianWindow:
    """The last `size` values and their median, kept sorted as they come and go: np.median of
    the window's values (the same number: the middle value, or the two middle values' mean;
    NaN while one is NaN) without sorting it again at every reading."""

    def __init__(self, size: int) -> None:
        self._values: deque[float] = deque()
        self._sorted: list[float] = []  # the values that are not NaN, in order
        self._size = size
        self._nans = 0

    def __len__(self) -> int:
        return len(self._values)

    def extend(self, values) -> None:
        for v in values:
            if len(self._values) == self._size:
                old = self._values.popleft()
                if old != old:
                    self._nans -= 1
                else:
                    del self._sorted[bisect.bisect_left(self._sorted, old)]
            self._values.append(v)
            if v != v:
                self._nans += 1
            else:
                bisect.insort(self._sorted, v)

    def median(self) -> float:
        if self._nans:
            return float("nan")
        ordered, n = self._sorted, len(self._sorted)
        mid = n // 2
        return ordered[mid] if n % 2 else (ordered[mid - 1] + ordered[mid]) / 2.0


class JointEstimator:
    """Filters one joint group; `update(reading, command, elapsed_s)` returns the estimate."""

    def __init__(self, max_velocity_rad_s, *, lag_frac: float = 0.05, settle_s: float = 0.03,
                 drift_rad: float = 1e-5, outlier_sigmas: float = 5.0, window: int = 96,
                 min_samples: int = 8) -> None:
        self.max_velocity_rad_s = np.asarray(max_velocity_rad_s, float)
        self.lag_frac = float(lag_frac)
        self.settle_s = float(settle_s)
        self.outlier_sigmas = float(outlier_sigmas)

        self.drift_rad = float(drift_rad)
        self.min_samples = int(min_samples)
        self._excess = _MedianWindow(int(window))
        self._offset: np.ndarray | None = None
        self._var: np.ndarray | None = None
        self._command: np.ndarray | None = None
        self.estimate_rad: np.ndarray | None = None

    @property
    def noise_std_rad(self) -> float:
        """The encoder noise estimated so far (NaN before `min_samples` readings)."""
        if len(self._excess) < self.min_samples:
            return float("nan")
        return math.sqrt(self._excess.median() / _CHI2_1_MEDIAN)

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
            elapsed_s = max(float(elapsed_s), 0.0)
            reach = self.max_velocity_rad_s * elapsed_s
            remaining = np.sign(offset) * np.maximum(np.abs(offset) - reach, 0.0)
            travel_s = np.abs(offset) / self.max_velocity_rad_s
            decay = np.exp(-np.maximum(elapsed_s - travel_s, 0.0) / self.settle_s)
            unsure = np.abs(remaining) + self.lag_frac * np.abs(offset) * decay
            prior_var = self._var + unsure ** 2 + self.drift_rad ** 2
            self._offset = remaining
            innovation = measured - self._offset
            finite = np.isfinite(prior_var)
            # without an estimate yet the old offset was the last reading: twice the noise
            excess = np.where(finite, innovation ** 2 - np.where(finite, prior_var, 0.0),
                              0.5 * innovation ** 2 - unsure ** 2)
            self._excess.extend(np.maximum(excess, 0.0).tolist())
            noise_var = self.noise_std_rad ** 2
            if np.isfinite(noise_var):
                outlier = finite & (innovation ** 2 > self.outlier_sigmas ** 2 *
                                    (np.where(finite, prior_var, 0.0) + noise_var))
                finite = finite & ~outlier  # restart those joints from the reading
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


class FilteredJoints:
    """A `JointEstimator` per joint group, read against the commands last sent: what every stage
    that reads its head (or arm) while foveating needs, in one place."""

    def __init__(self, world, groups: tuple[str, ...]) -> None:
        self.world = world
        self.groups = tuple(groups)
        self.estimators = {g: JointEstimator(world.groups[g].max_velocity_rad_s)
                           for g in self.groups}
        self._last_read_s: float | None = None

    def read(self) -> tuple[np.ndarray, ...]:
        """One filtered reading per group, in the order given, from a fresh encoder reading."""
        now = float(self.world.time_s)
        elapsed = 0.0 if self._last_read_s is None else now - self._last_read_s
        self._last_read_s = now
        return tuple(self.estimators[g].update(self.world.read_joints(g),
                                               self.world.commanded_joints(g), elapsed)
                     for g in self.groups)
