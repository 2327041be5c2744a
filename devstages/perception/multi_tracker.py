"""Many objects and one hand, each with a constant-velocity Kalman filter (filterpy), identities
kept through occlusion.

D5.2 section 4.3: "every object can have three movement states: static, moving and being moved. When
an object is moving its velocity profile can be predicted with Newtonian dynamics, when being
moved, it has the same velocity as the hand." The prediction follows the state: a static track
holds still (so a hand passing in front does not make it drift), a moving one coasts on its
velocity, one being moved goes with the hand. Measurements are associated to tracks of the same
colour by the Hungarian method on the distance to the prediction, gated by the filter's own
uncertainty; a track not seen keeps its identity and coasts (filterpy `update(None)`) however
long it is hidden, because objects on a table do not vanish, they are covered. A track coasting
on its own velocity slows down (objects on a table stop: friction) and, unseen a few frames, is
taken to lie still where it went under cover: a velocity read from one biased measurement (an
object half covered by a passing arm) must not fly the track off the table. The caller may weigh
each associated measurement (`weigh`): a partial view of an object at rest is seen but not used.

Stillness is judged the way the measurements were made (`StereoView`): a point triangulated from
two eyes is sharp across its line of sight and about sqrt(2) range / baseline times vaguer along
it (0.5-1.3 cm std at 0.5-0.7 m from 128x96 eyes under pixel noise, against 1 mm across), so the
spread of a still object's points along the line of sight is discounted by that ratio before it
is compared with `static_radius_m`; judged in plain metres, depth jitter alone read one frame in
ten as motion and broke the all-static run a task point needs.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import math
from typing import Callable

import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.optimize import linear_sum_assignment

from devstages.perception.tracker import constant_velocity_filter

STATIC, MOVING, BEING_MOVED = "static", "moving", "being_moved"
MOTION_STATES = (STATIC, MOVING, BEING_MOVED)
MAX_SPEED_M_S = 1.0  # the most a covered object's velocity uncertainty grows to (a hand's speed)


@dataclass(frozen=True)
class TrackerParams:
    dt_s: float
    measurement_std_m: float = 0.008
    accel_std_m_s2: float = 3.0
    gate_sigma: float = 4.0  # Mahalanobis gate on a measurement's distance to the prediction
    gate_min_m: float = 0.03  # never gate tighter than this (centroid jitter, partial views)
    gate_max_m: float = 0.35  # nor looser: a far blob of the same colour is another object
    reacquire_max_m: float = 0.6  # a lost track takes back its colour this far from where it was
    reacquire_static_m: float = 0.12  # ... a track at rest only this far: an object that was
    #                                   not seen moving has not gone far, and a wider reach lets a
    #                                   covered one take a same-coloured object carried past it
    birth_frames: int = 3  # an unexplained measurement must persist this long to start a track
    static_window: int = 3  # frames over which "static" and "still" are judged
    static_radius_m: float = 0.012  # an object whose positions stay within this is static
    hold_radius_m: float = 0.15  # an object moving this near the hand is being moved
    coast_velocity_keep: float = 0.5  # a moving track not seen keeps this much of its velocity
    #                                   per frame (an object on a table slows down)
    rest_after_misses: int = 3  # a moving track unseen this many frames is taken to lie still


@dataclass(frozen=True)
class StereoView:
    """Where a frame's measurements were triangulated from: the two eyes' centres. Depth error
    over lateral error of a stereo point at range r is about sqrt(2) r / baseline (pixel noise in
    both eyes adds in the disparity)."""

    left_m: np.ndarray
    right_m: np.ndarray

    @property
    def centre_m(self) -> np.ndarray:
        return 0.5 * (np.asarray(self.left_m, float) + np.asarray(self.right_m, float))

    @property
    def baseline_m(self) -> float:
        return float(np.linalg.norm(np.asarray(self.left_m, float) -
                                    np.asarray(self.right_m, float)))

    def depth_ratio(self, point_m: np.ndarray) -> float:
        if self.baseline_m <= 0:
            return 1.0
        return max(1.0, math.sqrt(2.0) * float(np.linalg.norm(point_m - self.centre_m))
                   / self.baseline_m)

    def lateral(self, points) -> np.ndarray:
        """The points with their spread along the mean line of sight scaled down by the depth
        ratio: what is left is as precise in every direction as the lateral measurement."""
        pts = np.asarray(list(points), dtype=float)
        if len(pts) == 0:
            return pts
        mean = pts.mean(axis=0)
        sight = mean - self.centre_m
        norm = float(np.linalg.norm(sight))
        if norm <= 0:
            return pts
        sight /= norm
        along = (pts - mean) @ sight
        return pts - np.outer(along * (1.0 - 1.0 / self.depth_ratio(mean)), sight)


def _cv_filter(point_m: np.ndarray, p: TrackerParams) -> KalmanFilter:
    return constant_velocity_filter(point_m, p.dt_s, p.measurement_std_m, p.accel_std_m_s2,
                                    velocity_std_m_s=0.05)


@dataclass
class Track:
    """One object (or the hand): identity, colour, filter, motion state, recent positions."""

    id: int
    colour: str
    kf: KalmanFilter
    state: str = STATIC
    matched: bool = True  # a measurement was associated this frame
    measured: bool = True  # ... and used (a partial view may be associated but not used)
    frames_seen: int = 1
    misses: int = 0
    recent_m: deque = field(default_factory=lambda: deque(maxlen=8))
    view: "StereoView | None" = None  # the eyes of the last measurement used
    info: dict = field(default_factory=dict)  # per-frame extras the observer attaches

    @property
    def position_m(self) -> np.ndarray:
        return self.kf.x[:3, 0].copy()

    @property
    def velocity_m_s(self) -> np.ndarray:
        return self.kf.x[3:, 0].copy()

    def position_sigma_m(self) -> float:
        return float(np.sqrt(np.trace(self.kf.P[:3, :3]) / 3.0))


def spread_m(points) -> float:
    """Largest distance of a set of points from their mean (inf for fewer than two)."""
    pts = np.asarray(list(points), dtype=float)
    if len(pts) < 2:
        return float("inf")
    return float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))


class HandTracker:
    """The demonstrator's hand: a constant-velocity filter (whether it is still is judged in
    the image, where its silhouette is steadier than its 3-D point: see imitation/observer)."""

    def __init__(self, params: TrackerParams) -> None:
        self.p = params
        self.kf: KalmanFilter | None = None
        self.seen = False

    def step(self, point_m: np.ndarray | None) -> None:
        self.seen = point_m is not None
        if self.kf is None:
            if point_m is not None:
                self.kf = _cv_filter(np.asarray(point_m, float), self.p)
            return
        self.kf.predict()
        self.kf.update(None if point_m is None else np.asarray(point_m, float).reshape(3, 1))

    @property
    def active(self) -> bool:
        return self.kf is not None

    @property
    def position_m(self) -> np.ndarray | None:
        return None if self.kf is None else self.kf.x[:3, 0].copy()

    @property
    def velocity_m_s(self) -> np.ndarray:
        return np.zeros(3) if self.kf is None else self.kf.x[3:, 0].copy()


class MultiObjectTracker:
    """Tracks coloured objects from 3-D measurements [(colour, point_m), ...] per frame."""

    def __init__(self, params: TrackerParams) -> None:
        self.p = params
        self.tracks: list[Track] = []
        self._next_id = 0
        self._candidates: list[tuple[str, np.ndarray, int]] = []  # (colour, point, frames)
        self.frame = -1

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
        # the velocity a static or coasting track may have stays bounded (a hand's speed): the
        # velocity rows and columns scaled together, so the covariance stays a covariance
        # (scaling the velocity block alone breaks it after some 30 unseen frames: NaN)
        sigma_v = float(np.sqrt(max(np.max(np.diag(kf.P)[3:]), 0.0)))
        if sigma_v > MAX_SPEED_M_S:
            scale = np.ones(6)
            scale[3:] = MAX_SPEED_M_S / sigma_v
            kf.P = kf.P * np.outer(scale, scale)

    def _gate_m(self, track: Track) -> float:
        gate = self.p.gate_sigma * np.sqrt(track.position_sigma_m() ** 2 +
                                           self.p.measurement_std_m ** 2)
        return float(np.clip(gate, self.p.gate_min_m, self.p.gate_max_m))

    def step(self, measurements: list[tuple[str, np.ndarray]],
             hand: HandTracker | None = None,
             weigh: Callable[[Track, int], float] | None = None,
             view: StereoView | None = None) -> list[tuple[Track, int]]:
        """One frame: predict, associate, update, classify. Returns (track, measurement index)
        for the matched pairs, so the caller can attach what it knows of each measurement.
        `weigh(track, index)` (optional) scales the measurement's variance for that track
        (1: as good as any; inf: associated, so it starts no track, but not used). `view`
        (optional): the eyes the measurements were triangulated from (see StereoView); without
        it stillness is judged in plain metres."""
        self.frame += 1
        for track in self.tracks:
            self._predict(track, hand)
        pts = [np.asarray(m[1], float) for m in measurements]
        pairs, used = self._associate(measurements, pts)
        self._update(pairs, pts, hand, weigh, view)
        self._births([i for i in range(len(pts)) if i not in used], measurements, pts, pairs)
        return pairs

    def _associate(self, measurements, pts) -> tuple[list[tuple[Track, int]], set[int]]:
        """Each colour's tracks and measurements paired by least total distance within the
        tracks' gates, then the left-over ones within reacquire_max_m; (the pairs, the indices
        of the measurements used)."""
        pairs: list[tuple[Track, int]] = []
        used: set[int] = set()
        for colour in sorted({t.colour for t in self.tracks}):
            tracks = [t for t in self.tracks if t.colour == colour]
            idx = [i for i, m in enumerate(measurements) if m[0] == colour]
            if not idx:
                continue
            cost = np.array([[np.linalg.norm(pts[i] - t.position_m) for i in idx]
                             for t in tracks])
            gates = np.array([self._gate_m(t) for t in tracks])[:, None]
            big = 1e6
            rows, cols = linear_sum_assignment(np.where(cost <= gates, cost, big))
            taken = set()
            for r, c in zip(rows, cols):
                if cost[r, c] <= gates[r, 0]:
                    pairs.append((tracks[r], idx[c]))
                    used.add(idx[c])
                    taken.add(r)
            # object permanence: a measurement outside every gate is first offered to the
            # tracks of its colour that found nothing (an object reappearing where its covered
            # track did not expect it), before it may start a new track
            free_t = [r for r in range(len(tracks))
                      if r not in taken and self._may_reacquire(tracks[r])]
            free_m = [k for k, i in enumerate(idx) if i not in used]
            if free_t and free_m:
                sub = cost[np.ix_(free_t, free_m)]
                reach = np.array([self.p.reacquire_static_m if tracks[r].state == STATIC
                                  else self.p.reacquire_max_m for r in free_t])
                sub = np.where(sub <= reach[:, None], sub, 1e6)
                for r, c in zip(*linear_sum_assignment(sub)):
                    if sub[r, c] <= reach[r]:
                        pairs.append((tracks[free_t[r]], idx[free_m[c]]))
                        used.add(idx[free_m[c]])
        return pairs, used

    def _may_reacquire(self, track: Track) -> bool:
        """May a track that found nothing in its gate take a point within its reach?"""
        return True

    def _update(self, pairs, pts, hand, weigh, view) -> None:
        """Each track's filter updated with its paired measurement (its variance scaled by
        `weigh`), or without one; its misses and frames seen counted; classified."""
        matched = {id(t): i for t, i in pairs}
        for track in self.tracks:
            i = matched.get(id(track))
            scale = 1.0 if i is None or weigh is None else float(weigh(track, i))
            track.matched = i is not None
            track.measured = i is not None and math.isfinite(scale)
            if i is None:
                track.misses += 1
            else:
                track.misses = 0
                track.frames_seen += 1
            if track.measured:
                track.kf.update(pts[i].reshape(3, 1), R=track.kf.R * scale)
                track.recent_m.append(pts[i])
                track.view = view
            else:
                track.kf.update(None)
            self._classify(track, hand)

    def _births(self, unexplained: list[int], measurements, pts, pairs) -> None:
        """A measurement no track explains starts a track at once in the first frame (the
        robot surveys the table) and after `birth_frames` consecutive frames later on."""
        kept = []
        for i in unexplained:
            colour, point = measurements[i][0], pts[i]
            count = 1
            for c, p, n in self._candidates:
                if c == colour and np.linalg.norm(p - point) < self.p.gate_min_m:
                    count = n + 1
                    break
            if self.frame == 0 or count >= self.p.birth_frames:
                track = Track(self._next_id, colour, _cv_filter(point, self.p))
                track.recent_m.append(point)
                self._next_id += 1
                self.tracks.append(track)
                pairs.append((track, i))
            else:
                kept.append((colour, point, count))
        self._candidates = kept

    def _classify(self, track: Track, hand: HandTracker | None) -> None:
        """static / moving / being moved from the recent measured positions and the hand."""
        p = self.p
        if not track.measured:
            if track.state == MOVING and track.misses >= p.rest_after_misses:
                track.state = STATIC  # it came to rest under cover
                track.kf.x[3:, 0] = 0.0
            return  # a covered object keeps its state (and its prediction follows it)
        window = list(track.recent_m)[-p.static_window:]
        if len(window) < p.static_window and track.state == STATIC:
            return
        if track.view is not None:
            window = track.view.lateral(window)
        if spread_m(window) <= p.static_radius_m:
            track.state = STATIC
            return
        if hand is not None and hand.active and np.linalg.norm(
                track.position_m - hand.position_m) <= p.hold_radius_m:
            track.state = BEING_MOVED
        else:
            track.state = MOVING

    def by_id(self) -> dict[int, Track]:
        return {t.id: t for t in self.tracks}
