"""The demonstrator's script pieces: the minimum-jerk profile, goal reaches, waits, and the
segments a script step expands into (devstages/sim/demonstrator.py plays them)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def min_jerk(tau: float) -> float:
    """Flash & Hogan position profile on [0, 1]: zero speed and acceleration at both ends."""
    t = min(max(tau, 0.0), 1.0)
    return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


@dataclass(frozen=True)
class GoalReach:
    """A reach for an object: the hand ends APPROACH_M above it (a pre-grasp, no contact).

    `lateral_curvature` bows the path sideways (signed fraction of the movement length, positive
    to the hand's left as it moves); `switch_to` names a second goal the hand turns to when
    `switch_at_frac` of the first movement's time has passed (duration 0: from the distance).
    """

    object: str
    duration_s: float = 0.0
    peak_speed_m_s: float = 0.0  # 0: the demonstrator's configured speed
    lateral_curvature: float = 0.0
    switch_to: str = ""
    switch_at_frac: float = 0.5
    second_duration_s: float = 0.0


@dataclass(frozen=True)
class WaitForRobot:
    """Wait until the robot's arm has moved and then been still for `still_s` (or `timeout_s`)."""

    still_s: float = 0.4
    speed_rad_s: float = 0.05
    timeout_s: float = 15.0
    reaction_s: float = 0.3
    groups: tuple[str, ...] = ("arm",)


@dataclass
class _Segment:
    kind: str  # move | pause | attach | detach | wait_robot
    duration_s: float = 0.0
    end_m: np.ndarray | None = None
    start_m: np.ndarray | None = None
    object: str = ""
    elapsed_s: float = 0.0
    lateral: float = 0.0  # sideways bulge, fraction of the movement length
    first_duration_s: float = 0.0  # of the first movement when a second is superimposed
    second_end_m: np.ndarray | None = None  # a superimposed second movement (goal switch)
    switch_s: float = 0.0
    second_duration_s: float = 0.0
    goal: str = ""  # object name the movement aims at (timeline)
    second_goal: str = ""
    wait: WaitForRobot | None = None
    seen_moving: bool = False
    still_s: float = 0.0
