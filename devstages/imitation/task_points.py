"""The online task-point detector of D5.2 section 4.3.

"The algorithm will mark every point in the trajectories of the objects that satisfy the
following constraints: all objects are static, the hand is not moving and the hand is not
occluding any object." Frame by frame: a task point is marked when the constraints have held for
`confirm_frames` frames in a row (one noisy frame is not a key image), once per stretch, and
only when the objects are arranged differently from the previous task point (the demonstrator
pausing twice over one arrangement is one key image, not two).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class FrameCues:
    """What the robot saw in one frame, the detector's whole input."""

    frame: int
    all_static: bool
    hand_still: bool
    occluded: tuple[int, ...]  # ids of objects the hand covers (or that are not seen)
    positions_m: dict[int, np.ndarray]  # track id -> position

    @property
    def quiet(self) -> bool:
        return self.all_static and self.hand_still and not self.occluded


@dataclass
class TaskPoint:
    index: int
    frame: int  # the frame at which it was marked (online: no look-ahead)
    first_quiet_frame: int
    positions_m: dict[int, np.ndarray]
    moved: tuple[int, ...] = ()  # ids that moved since the previous task point


@dataclass
class TaskPointDetector:
    confirm_frames: int = 3
    change_m: float = 0.03  # an object displaced more than this is a new arrangement
    points: list[TaskPoint] = field(default_factory=list)
    _run: list[FrameCues] = field(default_factory=list)
    _marked_this_run: bool = False

    def step(self, cues: FrameCues) -> TaskPoint | None:
        """Feed one frame; returns the new task point when this frame marks one."""
        if not cues.quiet:
            self._run.clear()
            self._marked_this_run = False
            return None
        self._run.append(cues)
        if self._marked_this_run or len(self._run) < self.confirm_frames:
            return None
        self._marked_this_run = True
        recent = self._run[-self.confirm_frames:]
        ids = set.intersection(*(set(c.positions_m) for c in recent))
        positions = {i: np.mean([c.positions_m[i] for c in recent], axis=0) for i in sorted(ids)}
        moved = self._moved(positions)
        if self.points and not moved and set(positions) == set(self.points[-1].positions_m):
            return None
        point = TaskPoint(len(self.points), cues.frame, self._run[0].frame, positions,
                          tuple(moved))
        self.points.append(point)
        return point

    def _moved(self, positions: dict[int, np.ndarray]) -> list[int]:
        if not self.points:
            return []
        last = self.points[-1].positions_m
        return [i for i, p in positions.items()
                if i not in last or np.linalg.norm(p - last[i]) > self.change_m]
