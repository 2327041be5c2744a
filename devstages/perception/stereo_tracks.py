"""Several coloured things tracked at once in 3-D from the two eye images (D5.2 section 2.6:
"a stereovision system tracks the hand of the demonstrator as well as the two potential targets").

Each thing has a colour; in every control step its blob is found in both images, the two
centroids are triangulated through the head's own kinematics (`HeadModel`, from the read joints,
so a wrong model or noisy encoders show up here as they would on a robot), and a constant-velocity
Kalman filter (filterpy, `PointTracker`) smooths the point and estimates its velocity. A blob
seen by one eye only, or smaller than usual (partly hidden, e.g. behind the robot's own arm:
a centroid of what is left of a blob is off by centimetres), is not trusted: the filter of a
moving thing coasts on its prediction (for a few steps, then the track is dropped), a thing at
rest stays where it was last seen.

The demonstrator's skin is close in chromaticity to the brown table (0.022 apart), so a colour
can ask for a tighter chromaticity match, a brightness band relative to its reference colour
(the lit table is darker than lit skin) and a small box blur first (pixel noise std 8 moves a
single pixel's chromaticity by about 0.02, the blurred image's by a third of that).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from devstages.perception.blobs import Blob, channel_mean, chroma_distance2, chromaticity
from devstages.perception.tracker import PointTracker


@dataclass(frozen=True)
class ColourModel:
    """What a tracked thing looks like."""

    rgb: tuple[float, float, float]
    max_chroma_distance: float = 0.08
    min_brightness_ratio: float = 0.0  # pixel mean channel / reference mean channel, at least
    max_brightness_ratio: float = np.inf
    blur_px: int = 1  # box blur size before segmenting (1: none)
    min_area_px: int = 2
    pick: str = "largest"  # or "lowest": of the blobs at least a quarter of the largest, the
    #                        lowest in the image (a hand below the face of the same colour)


def _features(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(chromaticity (H, W, 2), mean channel (H, W)) of a float RGB image."""
    return chromaticity(img), channel_mean(img)


def _model_mask(features, model: ColourModel) -> np.ndarray:
    chroma, brightness = features
    ref = np.asarray(model.rgb, dtype=np.float32)
    dist2 = chroma_distance2(chroma, chromaticity(ref))
    ratio = brightness / max(float(ref.mean()), 1.0)
    return ((dist2 <= model.max_chroma_distance ** 2) & (ratio >= model.min_brightness_ratio)
            & (ratio <= model.max_brightness_ratio) & (brightness >= 40.0))


def _pick_blob(mask: np.ndarray, min_area_px: int, pick: str = "largest") -> Blob | None:
    """Like blobs.largest_blob, but fills holes only inside the winner's bounding box (the
    whole-image fill costs more than everything else here). Labelled inside the mask's own
    bounding box: the same components, numbered in the same raster order."""
    any_rows = np.flatnonzero(mask.any(axis=1))
    if any_rows.size == 0:
        return None
    any_cols = np.flatnonzero(mask.any(axis=0))
    r0, c0 = int(any_rows[0]), int(any_cols[0])
    labels, n = ndimage.label(mask[r0:int(any_rows[-1]) + 1, c0:int(any_cols[-1]) + 1],
                              structure=np.ones((3, 3), dtype=bool))
    areas = np.bincount(labels.ravel())[1:]
    boxes = ndimage.find_objects(labels)
    best = int(np.argmax(areas)) + 1
    if pick == "lowest":
        big = [i for i in range(n) if areas[i] >= 0.25 * areas[best - 1]]
        best = max(big, key=lambda i: boxes[i][0].stop) + 1
    rows_sl, cols_sl = boxes[best - 1]
    crop = ndimage.binary_fill_holes(labels[rows_sl, cols_sl] == best)
    area = int(crop.sum())
    if area < min_area_px:
        return None
    rows, cols = np.nonzero(crop)
    rows = rows + (rows_sl.start + r0)
    cols = cols + (cols_sl.start + c0)
    h, w = mask.shape
    bbox = (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max()))
    border = bbox[0] == 0 or bbox[1] == 0 or bbox[2] == w - 1 or bbox[3] == h - 1
    return Blob(np.array([cols.mean() + 0.5, rows.mean() + 0.5]), area, bbox, bool(border))


def colour_blobs(image: np.ndarray, models: dict[str, ColourModel]) -> dict[str, Blob | None]:
    """The largest blob of each model's colour in an (H, W, 3) RGB image (features computed
    once per blur size)."""
    img = np.asarray(image)[..., :3].astype(np.float32)
    features: dict[int, tuple] = {}
    out = {}
    for name, model in models.items():
        if model.blur_px not in features:
            src = img if model.blur_px <= 1 else ndimage.uniform_filter(
                img, size=(model.blur_px, model.blur_px, 1))
            features[model.blur_px] = _features(src)
        out[name] = _pick_blob(_model_mask(features[model.blur_px], model), model.min_area_px,
                               model.pick)
    return out


def colour_blob(image: np.ndarray, model: ColourModel) -> Blob | None:
    """The largest blob of `model`'s colour in an (H, W, 3) RGB image."""
    return colour_blobs(image, {"_": model})["_"]


@dataclass
class Track:
    """One tracked thing: the filter, and what the last images showed."""

    name: str
    model: ColourModel
    filter: PointTracker
    usual_area_px: dict[str, float] = field(default_factory=dict)
    seen: bool = False
    occluded: bool = False
    occluded_steps: int = 0
    seen_in_scene: bool = False  # seen since the last `new_scene`
    blobs: dict[str, Blob | None] = field(default_factory=dict)
    measured_m: np.ndarray | None = None

    @property
    def active(self) -> bool:
        return self.filter.active

    @property
    def position_m(self) -> np.ndarray:
        return self.filter.position_m

    @property
    def velocity_m_s(self) -> np.ndarray:
        return self.filter.velocity_m_s

    def message(self) -> dict:
        out = {"seen": self.seen, "occluded": self.occluded, "active": self.active}
        if self.active:
            out["position_m"] = self.position_m.round(4).tolist()
            out["velocity_m_s"] = self.velocity_m_s.round(4).tolist()
            out["speed_m_s"] = round(float(np.linalg.norm(self.velocity_m_s)), 4)
            out["misses"] = self.filter.misses
        for eye, blob in self.blobs.items():
            out[f"{eye}_centroid_px"] = None if blob is None else blob.centroid_px.round(2).tolist()
        return out


class StereoTracks:
    """Blob -> triangulation -> Kalman filter for each named colour, once per control period."""

    def __init__(self, head, control_period_s: float, models: dict[str, ColourModel], *,
                 moving: tuple[str, ...] = (), occlusion_area_frac: float = 0.8,
                 max_coast_steps: int = 6, max_occluded_steps: int = 60,
                 correct_m=None) -> None:
        self.head = head
        # a learnt map from the head model's 3-D point to where it really is (e.g. the fixation
        # correction fitted to the arm-head map's babbling); None: the head model's point as is
        self.correct_m = correct_m
        self.occlusion_area_frac = occlusion_area_frac
        self.max_coast_steps = max_coast_steps
        self.max_occluded_steps = max_occluded_steps
        self.moving = tuple(moving)
        self.tracks: dict[str, Track] = {}
        for name, model in models.items():
            # things that move (a hand) get a livelier motion model than objects at rest; stereo
            # depth of a small blob 0.5 m away jitters by about a centimetre
            accel = 2.0 if name in moving else 0.2
            self.tracks[name] = Track(name, model, PointTracker(
                control_period_s, measurement_std_m=0.02 if name in moving else 0.008,
                accel_std_m_s2=accel, reset_jump_m=0.15 if name in moving else 0.06))

    def reset(self) -> None:
        for track in self.tracks.values():
            track.filter.reset()
            track.usual_area_px.clear()
            track.seen = track.occluded = False
            track.occluded_steps = 0
            track.measured_m = None

    def update(self, images: dict[str, np.ndarray], q_neck, q_eyes,
               ignore: frozenset = frozenset()) -> dict[str, Track]:
        """One control period. Things in `ignore` are not measured (e.g. known to be behind
        the robot's own arm): things at rest hold, moving ones coast."""
        models = {name: track.model for name, track in self.tracks.items()}
        seen = {eye: colour_blobs(images[eye], models) for eye in ("left", "right")}
        for name, track in self.tracks.items():
            blobs = {eye: seen[eye][name] for eye in ("left", "right")}
            if name in ignore:
                blobs = {"left": None, "right": None}
            track.blobs = blobs
            track.occluded = False
            point = None
            if blobs["left"] is not None and blobs["right"] is not None:
                ray_point = self.head.triangulate(blobs["left"].centroid_px,
                                                  blobs["right"].centroid_px, q_neck, q_eyes)
                if not ray_point.degenerate:
                    point = ray_point.point_m if self.correct_m is None else \
                        np.asarray(self.correct_m(ray_point.point_m), float)
                # a thing at rest that looks much smaller where it was is partly hidden (its
                # centroid is then off by centimetres); far from there it has been moved, and a
                # moving thing changes size with its distance: neither is an occlusion
                near = point is not None and track.active and float(
                    np.linalg.norm(point - track.position_m)) < track.filter.reset_jump_m
                track.occluded = name not in self.moving and near and any(
                    blobs[eye].area_px < self.occlusion_area_frac * track.usual_area_px[eye]
                    for eye in blobs if eye in track.usual_area_px)
                track.occluded_steps = track.occluded_steps + 1 if track.occluded else 0
                if track.occluded_steps > self.max_occluded_steps:
                    track.occluded, track.occluded_steps = False, 0  # it looks like this now
                    track.usual_area_px.clear()
                if track.occluded:
                    point = None
                elif point is not None:
                    # the unhidden size: rises at once, forgets slowly (a hand sliding over a
                    # target hides it step by step; an average would shrink along with it)
                    for eye, blob in blobs.items():
                        old = track.usual_area_px.get(eye, 0.0)
                        track.usual_area_px[eye] = max(0.98 * old, float(blob.area_px))
            track.seen = point is not None
            track.seen_in_scene |= track.seen
            track.measured_m = point
            if point is None and name not in self.moving and track.filter.active:
                track.filter.misses += 1  # a thing at rest stays where it was last seen
                continue
            track.filter.step(point)
            if track.filter.misses > self.max_coast_steps:
                track.filter.reset()  # lost: a coasting filter would wander off
        return self.tracks

    def new_scene(self) -> None:
        """The scene may have been re-laid (between rounds of a game): things at rest are
        looked at afresh (their usual size is forgotten, each must be seen again to count as
        present); positions are kept, a thing not moved needs no new start."""
        for name, track in self.tracks.items():
            if name not in self.moving:
                track.usual_area_px.clear()
                track.occluded_steps = 0
                track.seen_in_scene = False

    def coast(self) -> None:
        """A control period without images: moving things advance on their motion model (no
        miss is counted: nothing was looked for); things at rest stay."""
        for name in self.moving:
            track = self.tracks[name]
            if track.filter.active:
                track.filter.kf.predict()

    def positions_m(self, names) -> dict[str, np.ndarray]:
        """Current estimates of the named tracks that have started."""
        return {n: self.tracks[n].position_m for n in names if self.tracks[n].active}
