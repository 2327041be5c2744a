"""How far apart the robot's own eyes place an object that did not move, learned from its own
looks: the check of an absolute step cannot be finer than that.

After each step the robot maps its objects again; an object the hand did not move lies where
it lay, so the distance between the two looks is its eyes' own look-to-look spread (clean eyes:
a few millimetres; noisy ones: a centimetre and more). A displacement it checks is the
difference of two looks, so the check's bound is `SPREAD_FACTOR` times the median of those
distances (for round Gaussian noise the distance between two looks has the displacement
error's spread: 2.1 medians bound 95 % of it), and never finer than the stage's
`absolute_check_m`. Knocked objects are outliers the median ignores."""

from __future__ import annotations

import numpy as np

SPREAD_AFTER = 5  # look pairs seen before the learned spread replaces the floor
SPREAD_FACTOR = 2.1


class EyePrecision:
    """The look-to-look distances of unmoved objects and the absolute check they allow."""

    def __init__(self, floor_m: float) -> None:
        self.floor_m = float(floor_m)
        self.look_to_look_m: list[float] = []

    def record(self, before: dict, after: dict, unmoved) -> None:
        """`before`, `after`: name -> (x, y) of two looks; `unmoved`: names the hand left."""
        for name in unmoved:
            if name in before and name in after:
                self.look_to_look_m.append(float(np.linalg.norm(
                    np.subtract(after[name][:2], before[name][:2]))))

    def check_m(self) -> float:
        if len(self.look_to_look_m) < SPREAD_AFTER:
            return self.floor_m
        return max(self.floor_m, SPREAD_FACTOR * float(np.median(self.look_to_look_m)))
