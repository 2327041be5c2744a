"""The objects on the demonstrator's table as the watching robot tracks them: the multi-object
tracker (perception/multi_tracker.py) with two rules that hold for solid objects on a table.

- **A known object is not born again.** After the first frame (the robot's survey of the table)
  a measurement no track explains starts a track only if it lies farther than `birth_clear_m`
  from every track of its colour. Nearer, it is a second view of that object: the demonstrator's
  arm across a blob cuts it in two, and the smaller part, paired across the eyes, is a stereo
  point a few centimetres from the object's track, unexplained because the larger part took the
  track. Born, it stood in for the object whenever the arm hid the larger part, and the object's
  identity went back and forth between the two tracks. Two objects cannot lie closer than their
  sizes, so a clearance of about one object's width loses no object.
- **Covariance kept a covariance.** A track unseen for long (a static object under the hand)
  has its velocity uncertainty bounded at a hand's speed; it is bounded by scaling the velocity
  rows and columns of P together (P <- D P D), which keeps P positive semi-definite. Scaling the
  velocity block alone broke that after about 30 unseen frames: the position variance went
  negative, its square root NaN, and a track with a NaN gate can never take a measurement again.
"""

from __future__ import annotations

import numpy as np

from devstages.perception.multi_tracker import (BEING_MOVED, MOVING, STATIC, HandTracker,
                                                MultiObjectTracker, Track, TrackerParams)

MAX_SPEED_M_S = 1.0  # the most a covered object's velocity uncertainty grows to (a hand's speed)


class TableTracker(MultiObjectTracker):
    """MultiObjectTracker for objects on a table (see the module's docstring)."""

    def __init__(self, params: TrackerParams, birth_clear_m: float = 0.06) -> None:
        super().__init__(params)
        self.birth_clear_m = float(birth_clear_m)

    def _predict(self, track: Track, hand: HandTracker | None) -> None:
        kf = track.kf
        if track.state == STATIC:
            kf.x[3:, 0] = 0.0  # a static object stays put; only its uncertainty grows
        elif track.state == BEING_MOVED and not track.matched and hand is not None \
                and hand.active:
            kf.x[3:, 0] = hand.velocity_m_s  # hidden in the hand: goes where the hand goes
        elif track.state == MOVING and not track.measured:
            kf.x[3:, 0] *= self.p.coast_velocity_keep  # unseen and on its own: slowing down
        kf.predict()
        sigma_v = float(np.sqrt(max(np.max(np.diag(kf.P)[3:]), 0.0)))
        if sigma_v > MAX_SPEED_M_S:
            scale = np.ones(6)
            scale[3:] = MAX_SPEED_M_S / sigma_v
            kf.P = kf.P * np.outer(scale, scale)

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
