"""The objects on the demonstrator's table as the watching robot tracks them: the multi-object
tracker (perception/multi_tracker.py) with three rules that hold for solid objects on a table.

- **A known object is not born again.** After the first frame (the robot's survey of the table)
  a measurement no track explains starts a track only if it lies farther than `birth_clear_m`
  from every track of its colour. Nearer, it is a second view of that object: the demonstrator's
  arm across a blob cuts it in two, and the smaller part, paired across the eyes, is a stereo
  point a few centimetres from the object's track, unexplained because the larger part took the
  track. Born, it stood in for the object whenever the arm hid the larger part, and the object's
  identity went back and forth between the two tracks. Two objects cannot lie closer than their
  sizes, so a clearance of about one object's width loses no object.
- **A still track seen in the last frame is not lost.** Beyond its gate a measurement is
  offered to the unmatched tracks of its colour (object permanence: an object reappearing where
  its covered track did not expect it), but to a static one only if it was also unmatched in
  the frame before. An object seen at rest a frame ago is not 4 sigma away now; what lies there
  is another object's blob, or a blob merged in the image with the arm or a same-coloured
  neighbour and paired across the eyes into a point between them. (A moving track keeps the
  offer: how fast its object goes is known poorly, and its object may be where it did not
  expect it after a single frame.) Taken, such a point dragged a just-placed
  object's track into "being moved" and on to a same-coloured object the hand went to pick up.
- **An object seen coming to rest knows its velocity.** A track carried out of sight in the
  hand comes back with a velocity uncertainty of a hand's speed, so for some frames after it
  is seen at rest its gate stays at its widest (35 cm). When its measurements show it static,
  its velocity covariance is set back to that of a track first seen at rest
  (`velocity_std_m_s`, cross terms zero): the gate of the object just put down is again a few
  centimetres, and a same-coloured blob a hand's reach away is not taken for it.
"""

from __future__ import annotations

import numpy as np

from devstages.perception.multi_tracker import (BEING_MOVED, MOVING, STATIC, HandTracker,
                                                MultiObjectTracker, Track, TrackerParams)

REST_VELOCITY_STD_M_S = 0.05  # a track's velocity uncertainty when first seen at rest


class TableTracker(MultiObjectTracker):
    """MultiObjectTracker for objects on a table (see the module's docstring)."""

    def __init__(self, params: TrackerParams, birth_clear_m: float = 0.06) -> None:
        super().__init__(params)
        self.birth_clear_m = float(birth_clear_m)

    def _may_reacquire(self, track: Track) -> bool:
        """Only a track unmatched this frame and the one before if static (a still object seen
        a frame ago is where it was: a point beyond its gate is another object's)."""
        return track.misses > 0 or track.state != STATIC

    def _classify(self, track: Track, hand: HandTracker | None) -> None:
        was = track.state
        super()._classify(track, hand)
        if track.measured and track.state == STATIC and was != STATIC:
            kf = track.kf
            kf.P[:3, 3:] = 0.0
            kf.P[3:, :3] = 0.0
            kf.P[3:, 3:] = REST_VELOCITY_STD_M_S ** 2 * np.eye(3)

    def _births(self, unexplained: list[int], measurements, pts, pairs) -> None:
        if self.frame > 0:
            unexplained = [i for i in unexplained if not self._known(measurements[i][0], pts[i])]
        super()._births(unexplained, measurements, pts, pairs)

    def _known(self, colour: str, point_m: np.ndarray) -> bool:
        """Is there a track of this colour within `birth_clear_m` of the point?"""
        return any(t.colour == colour and
                   float(np.linalg.norm(t.position_m - point_m)) <= self.birth_clear_m
                   for t in self.tracks)


__all__ = ["TableTracker", "STATIC", "MOVING", "BEING_MOVED"]
