"""The demonstrator's arm as geometry: closed-form inverse kinematics of a shoulder-yaw/pitch +
elbow + wrist arm holding its hand at a fixed pitch, and what it can reach. Plain numpy: the
demonstrator (sim/demonstrator.py) sets the joints it returns."""

from __future__ import annotations

import math

import numpy as np

HAND_PITCH_RAD = 2.0  # hand direction from hanging: pointing forward and down
HAND_CENTRE_OFFSET_M = (0.03, -0.08)  # wrist -> hand centre in the hand frame (URDF)


class DemonstratorArm:
    def __init__(self, shoulder_m, upper_m: float = 0.28, fore_m: float = 0.25,
                 yaw_rad: float = math.pi) -> None:
        self.shoulder_m = np.asarray(shoulder_m, dtype=float)
        self.yaw_rad = float(yaw_rad)  # which way the body faces (pi: -x, across the table)
        # shoulder to elbow, elbow to wrist (URDF)
        self.upper_m, self.fore_m = float(upper_m), float(fore_m)

    def can_reach(self, hand_m, margin_m: float = 0.01) -> bool:
        """Whether the hand can be put at `hand_m` (the two links reach it with margin)."""
        r, z = self.planar(np.asarray(hand_m, dtype=float))
        reach = math.hypot(r, z)
        return abs(self.upper_m - self.fore_m) + margin_m <= reach <= \
            self.upper_m + self.fore_m - margin_m

    def planar(self, hand_m: np.ndarray) -> tuple[float, float]:
        """The wrist's (horizontal, vertical) offset from the shoulder for a hand at `hand_m`."""
        d_world = np.asarray(hand_m, dtype=float) - self.shoulder_m
        c, s = math.cos(HAND_PITCH_RAD), math.sin(HAND_PITCH_RAD)
        hx, hz = HAND_CENTRE_OFFSET_M
        return (math.hypot(d_world[0], d_world[1]) - (c * hx - s * hz),
                d_world[2] - (s * hx + c * hz))

    def ik(self, hand_m: np.ndarray) -> tuple[float, float, float, float]:
        """Closed form: yaw towards the target, hand held at a fixed pitch (forward-down), the
        wrist placed behind the hand centre, then a planar two-link pitch/elbow (elbow below)."""
        d_world = np.asarray(hand_m, dtype=float) - self.shoulder_m
        if self.yaw_rad == math.pi:  # the usual seat, exactly (no rounding of sin(pi))
            d = np.array([-d_world[0], -d_world[1], d_world[2]])
        else:
            c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
            d = np.array([c * d_world[0] + s * d_world[1], -s * d_world[0] + c * d_world[1],
                          d_world[2]])  # into the body's facing frame
        yaw = math.atan2(d[1], d[0]) if abs(d[0]) + abs(d[1]) > 1e-9 else 0.0
        r, z = self.planar(hand_m)
        l1, l2 = self.upper_m, self.fore_m
        reach = min(max(math.hypot(r, z), abs(l1 - l2) + 1e-6), l1 + l2 - 1e-6)
        cos_inner = (l1 * l1 + l2 * l2 - reach * reach) / (2 * l1 * l2)
        elbow = math.pi - math.acos(min(max(cos_inner, -1.0), 1.0))
        phi = math.atan2(r, -z)  # angle of the wrist from hanging straight down
        pitch = phi - math.atan2(l2 * math.sin(elbow), l1 + l2 * math.cos(elbow))
        wrist = HAND_PITCH_RAD - pitch - elbow
        return yaw, pitch, elbow, wrist
