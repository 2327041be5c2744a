"""Watching a demonstration online, frame by frame, from the two eye images (D5.2 section 4.3).

Per frame: every palette blob and the skin in each eye; same-coloured blobs paired across the
eyes by how nearly their rays meet, and triangulated with the robot's own eye poses; the hand's
3-D point likewise; then the multi-object tracker, the occlusion test (an object is covered when
it is not seen in both eyes, when skin touches its blob, or when its blob shrank), the hand's
stillness (its skin silhouette overlaps the previous frame's in both eyes: steadier than its
3-D point, whose tip jitters by centimetres), and the task-point detector. At each task point
the scene is described: objects (colour, shape from the last frames' shading) and their
relations from both points of view, and the step is relational or absolute. No ground truth enters here; the stage scores the result separately.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from devstages.imitation.blob_pairing import (behind_its_colour, merge_fragments,
                                              stereo_measurements)
from devstages.imitation.relations import ROBOT, Viewer, describe, orderings_equal
from devstages.imitation.table_tracker import TableTracker
from devstages.imitation.task_description import ABSOLUTE, INITIAL, RELATIONAL
from devstages.imitation.task_points import FrameCues, TaskPoint, TaskPointDetector
from devstages.imitation.viewpoint import ViewpointEstimator, ViewpointParams, colour_mask
from devstages.perception.camera import Intrinsics
from devstages.perception.multi_tracker import HandTracker, STATIC, StereoView, TrackerParams
from devstages.perception.scene_blobs import (NO_EVIDENCE, ColourBlob, ShapeEvidence,
                                              classify_shape, hand_point_px, mask_overlap,
                                              palette_blobs, shape_evidence,
                                              skin_confuser_brightness, skin_mask, touches)
from devstages.perception.stereo import triangulate

EYES = ("left", "right")


@dataclass(frozen=True)
class ObserverParams:
    dt_s: float
    margin_m: float = 0.03
    viewpoint: ViewpointParams = ViewpointParams()  # the demonstrator's facing, estimated
    confirm_frames: int = 3
    change_m: float = 0.03
    area_drop: float = 0.75
    touch_px: int = 3  # skin this near an object's blob is handling or covering it
    touched_variance_scale: float = 4.0  # a blob the skin touches is measured this much less
    #                                      well (its edge is cut or merged by the hand)
    still_overlap: float = 0.7  # the hand is still while its skin region overlaps the last one
    #                             this much (intersection over union) in both eyes
    stereo_gap_m: float = 0.02
    pairing_prior: float = 0.1  # metres of ray gap per metre from the nearest track of the
    #                             colour, when same-coloured blobs could pair either way
    min_area_px: int = 4
    blur_px: float = 0.8  # Gaussian smoothing before segmentation: steadies blob edges in noise
    moved_m: float = 0.04  # a partial view shifts a still object's point less than this
    birth_clear_m: float = 0.06  # a new track needs this clearance from its colour's tracks
    #                              (nearer, it is a second view of a known object: TableTracker)
    on_support: bool = True  # at a task point the objects rest on one horizontal surface: place
    #                          them where their lines of sight meet it (see _on_support)
    tracker: TrackerParams | None = None


@dataclass
class KeyPoint:
    """A task point as the robot describes it (track ids; names are given at the end)."""

    point: TaskPoint
    positions_m: dict[int, np.ndarray]  # as described: on the support surface (see _on_support)
    step: str
    relations: dict[str, list]  # viewer -> [[subject id, relation, object ids...]]
    absolute_m: dict[int, dict[str, list]]


@dataclass
class ObservedFrame:
    frame: int
    cues: FrameCues
    key_point: KeyPoint | None
    message: dict  # for the log: tracks with their state, the hand, the cues


@dataclass
class _TrackNotes:
    ref_area: dict[str, float] = field(default_factory=dict)
    evidence: ShapeEvidence = NO_EVIDENCE
    blobs: dict[str, ColourBlob] = field(default_factory=dict)


class TaskObserver:
    def __init__(self, params: ObserverParams, palette: dict[str, tuple[int, int, int]],
                 skin_rgb: tuple[int, int, int], intrinsics: dict[str, Intrinsics],
                 *, shirt_rgb: tuple[int, int, int], table_rgb: tuple[int, int, int]) -> None:
        """`shirt_rgb`, `table_rgb`: the demonstrator's shirt and the table (the viewpoint is
        estimated from the torso's outline against the table)."""
        self.p = params
        self.palette = dict(palette)
        self.skin_rgb = skin_rgb
        self.intr = intrinsics
        tp = params.tracker or TrackerParams(dt_s=params.dt_s)
        self.tracker = TableTracker(tp, params.birth_clear_m)
        self.hand = HandTracker(tp)
        self.detector = TaskPointDetector(params.confirm_frames, params.change_m)
        self.viewpoint = ViewpointEstimator(params.viewpoint, intrinsics, shirt_rgb, table_rgb)
        self.key_points: list[KeyPoint] = []
        self.notes: dict[int, _TrackNotes] = {}
        self._confuser: dict[str, float] = {}
        self._rest_px: dict[str, np.ndarray | None] = {}
        self._recent_images: deque = deque(maxlen=params.confirm_frames)
        self._last_skin: dict[str, np.ndarray] = {}
        self._eyes_m: np.ndarray | None = None
        self._still_run: deque = deque(maxlen=max(tp.static_window - 1, 1))
        self.frames = 0

    # ---- one frame ----------------------------------------------------------------------------
    def observe(self, images: dict[str, np.ndarray], eye_poses: dict[str, np.ndarray]
                ) -> ObservedFrame:
        frame = self.frames
        self.frames += 1
        blobs, skins, hand_px, smoothed = {}, {}, {}, {}
        for eye in EYES:
            img = smoothed[eye] = self._smooth(images[eye])
            if eye not in self._confuser:
                self._confuser[eye] = skin_confuser_brightness(img, self.skin_rgb)
            skins[eye] = skin_mask(img, self.skin_rgb, self._confuser[eye])
            bridge = skins[eye] | colour_mask(img, self.viewpoint.shirt_rgb,
                                              self.p.viewpoint.shirt_chroma)
            blobs[eye] = merge_fragments(palette_blobs(img, self.palette,
                                                        min_area_px=self.p.min_area_px), bridge)
            if eye not in self._rest_px:
                self._rest_px[eye] = hand_point_px(skins[eye], None)
            hand_px[eye] = hand_point_px(skins[eye], self._rest_px[eye])
        self._recent_images.append({e: images[e] for e in EYES})
        self._eyes_m = 0.5 * (eye_poses["left"][:3, 3] + eye_poses["right"][:3, 3])
        if self._last_skin:
            self._still_run.append(all(mask_overlap(skins[e], self._last_skin[e]) >=
                                       self.p.still_overlap for e in EYES))
        self._last_skin = skins
        hand_still = len(self._still_run) == self._still_run.maxlen and all(self._still_run)
        measurements, pairs_blobs = self._stereo(blobs, eye_poses)
        hand_point = None
        if hand_px["left"] is not None and hand_px["right"] is not None:
            ray = self._triangulate(hand_px["left"], hand_px["right"], eye_poses)
            if ray is not None and ray.gap_m < 3 * self.p.stereo_gap_m:
                hand_point = ray.point_m
        self.hand.step(hand_point)
        self.viewpoint.observe(smoothed, skins, hand_point, hand_still, eye_poses)
        view = StereoView(eye_poses["left"][:3, 3], eye_poses["right"][:3, 3])
        pairs = self.tracker.step(measurements, self.hand,
                                  weigh=self._weigher(pairs_blobs, skins,
                                                      [m[1] for m in measurements], view),
                                  view=view)
        self._prune()
        matched = {t.id: pairs_blobs[i] for t, i in pairs}
        occluded = self._occlusion(matched, skins, blobs, eye_poses)
        positions = {t.id: t.position_m for t in self.tracker.tracks}
        cues = FrameCues(frame, all(t.state == STATIC for t in self.tracker.tracks),
                         hand_still, tuple(sorted(occluded)), positions)
        point = self.detector.step(cues)
        key = self._key_point(point, matched) if point is not None else None
        return ObservedFrame(frame, cues, key, self._message(cues, occluded))

    def _smooth(self, image: np.ndarray) -> np.ndarray:
        if self.p.blur_px <= 0:
            return image
        out = ndimage.gaussian_filter(image.astype(np.float32), (self.p.blur_px, self.p.blur_px, 0))
        return np.clip(out + 0.5, 0, 255).astype(np.uint8)

    @property
    def viewers(self) -> tuple[Viewer, ...]:
        """The demonstrator as the robot believes it faces (estimated so far), and itself."""
        return (Viewer("demonstrator", self.viewpoint.yaw_rad), ROBOT)

    def _triangulate(self, uv_left, uv_right, poses):
        ray = triangulate(uv_left, uv_right, poses["left"], poses["right"], self.intr["left"],
                          self.intr["right"])
        if ray.degenerate or not 0.1 <= ray.range_m <= 2.5:
            return None
        return ray

    def _stereo(self, blobs, poses):
        """Pairs of same-coloured blobs whose rays nearly meet, as 3-D measurements."""
        return stereo_measurements(blobs, self.palette,
                                   lambda l, r: self._triangulate(l, r, poses),
                                   self.tracker.tracks, self.p.pairing_prior,
                                   self.p.stereo_gap_m)

    def _weigher(self, pair_blobs: list[dict], skins, points: list, view: StereoView):
        """How much each measurement is worth to a track. A still object's blob that shrank is
        a partial view (an arm in front): its centroid, and more so its stereo depth, is off by
        centimetres, enough to read a velocity, so it is not used, unless its point lies farther
        from the track than a partial view can shift it (`moved_m`, the line of sight's share
        discounted as stereo depth is vaguer) and no farther than a still object can have gone
        unseen (`reacquire_static_m`, in plain metres: a point paired wrongly across the eyes is
        off along the line of sight): then the hand has lifted the object, and a track that
        never used what it saw would stay on the table while its object is carried off. (Farther,
        it is another object's blob, or a phantom paired across the eyes from a blob that two
        same-coloured objects make in one eye.) A blob the skin touches is used with a larger
        variance."""
        touched: dict[int, bool] = {}

        def moved(track, i: int) -> bool:
            a, b = view.lateral([track.position_m, points[i]])
            return float(np.linalg.norm(a - b)) > self.p.moved_m and float(np.linalg.norm(
                points[i] - track.position_m)) <= self.tracker.p.reacquire_static_m

        def weigh(track, i: int) -> float:
            pair = pair_blobs[i]
            notes = self.notes.get(track.id)
            if track.state == STATIC and notes is not None and not moved(track, i) and any(
                    pair[e].area_px < self.p.area_drop * notes.ref_area.get(e, 0.0)
                    or pair[e].area_px * self.p.area_drop > notes.ref_area.get(e, math.inf)
                    for e in EYES):
                return math.inf  # shrunk: partly covered; grown: merged with another object
            if i not in touched:
                touched[i] = any(touches(skins[e], pair[e], self.p.touch_px) for e in EYES)
            return self.p.touched_variance_scale if touched[i] else 1.0
        return weigh

    def _prune(self) -> None:
        """A track born of a passing artefact (seen a few frames, then long gone) is dropped;
        a real object hidden for long is not (it was seen for many frames first)."""
        self.tracker.tracks = [t for t in self.tracker.tracks
                               if not (t.frames_seen < 2 * self.tracker.p.birth_frames
                                       and t.misses > 10)]

    def _occlusion(self, matched: dict[int, dict], skins, blobs, eye_poses) -> set[int]:
        occluded = set()
        for track in self.tracker.tracks:
            notes = self.notes.setdefault(track.id, _TrackNotes())
            pair = matched.get(track.id)
            notes.blobs = pair or {}
            if pair is None:
                if not behind_its_colour(track, blobs, skins, eye_poses, self.intr,
                                         self.p.touch_px):
                    occluded.add(track.id)
                continue
            covered = any(touches(skins[e], pair[e], self.p.touch_px) for e in EYES)
            shrunk = any(pair[e].area_px < self.p.area_drop * notes.ref_area.get(e, 0.0)
                         for e in EYES)
            grown = any(pair[e].area_px * self.p.area_drop > notes.ref_area.get(e, math.inf)
                        for e in EYES)  # merged with a same-coloured neighbour in the image
            if covered or shrunk:
                occluded.add(track.id)
            if track.state == STATIC and not covered and not grown:
                for e in EYES:
                    notes.ref_area[e] = max(0.97 * notes.ref_area.get(e, 0.0), pair[e].area_px)
            elif track.state != STATIC:
                notes.ref_area.clear()  # it moves: its size in the image will change
        return occluded

    # ---- key points -----------------------------------------------------------------------------
    def _on_support(self, positions: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
        """Depth from the table instead of from disparity. Stereo range is the weak part of a
        head model that is slightly wrong (a few tenths of a degree of vergence stretch 0.6 m by
        centimetres, more at the side than ahead), while the direction of each line of sight is
        good; objects lying on one table top are at one height, so each is moved along its line
        of sight from the eyes to the median height of them all."""
        if not self.p.on_support or len(positions) < 2 or self._eyes_m is None:
            return positions
        height = float(np.median([p[2] for p in positions.values()]))
        out = {}
        for i, p in positions.items():
            sight = p - self._eyes_m
            if sight[2] > -0.2 * np.linalg.norm(sight):  # too flat a view to use the surface
                out[i] = p
                continue
            out[i] = self._eyes_m + sight * (height - self._eyes_m[2]) / sight[2]
        return out

    def _key_point(self, point: TaskPoint, matched: dict[int, dict]) -> KeyPoint:
        placed = self._on_support(point.positions_m)
        self._gather_shape(matched)
        positions = {str(i): p for i, p in placed.items()}
        relations = {v.name: [r.as_list() for r in describe(positions, v, self.p.margin_m)]
                     for v in self.viewers}
        absolute: dict[int, dict[str, list]] = {}
        if not self.key_points:
            step = INITIAL
        else:
            before = {str(i): p for i, p in self.key_points[-1].positions_m.items()
                      if i in placed}
            after = {k: positions[k] for k in before}
            same = all(orderings_equal(before, after, v, self.p.margin_m) for v in self.viewers)
            step = ABSOLUTE if same and point.moved else RELATIONAL
            if step == ABSOLUTE:
                for i in point.moved:
                    xy = placed[i][:2]
                    absolute[i] = {v.name: v.coordinates(xy)[0].tolist() if v is not ROBOT
                                   else [float(xy[0]), float(xy[1])] for v in self.viewers}
        key = KeyPoint(point, placed, step, relations, absolute)
        self.key_points.append(key)
        return key

    def _gather_shape(self, matched: dict[int, dict]) -> None:
        """Shading evidence from the mean of the last frames (all objects static in them), its
        noise estimated from the same frames' spread, added to each object's evidence."""
        stack = {e: np.stack([f[e] for f in self._recent_images]).astype(np.float64)
                 for e in EYES}
        n = next(iter(stack.values())).shape[0]
        mean = {e: stack[e].mean(axis=0) for e in EYES}
        grey_var = {e: stack[e].mean(axis=-1).var(axis=0, ddof=1) / n if n > 1 else None
                    for e in EYES}
        for track_id, pair in matched.items():
            notes = self.notes.setdefault(track_id, _TrackNotes())
            for e in EYES:
                blob = pair[e]
                noise = 0.0
                if grey_var[e] is not None:
                    u0, v0, u1, v1 = blob.bbox_px
                    noise = float(np.mean(grey_var[e][v0:v1 + 1, u0:u1 + 1][blob.crop]))
                notes.evidence = notes.evidence + shape_evidence(mean[e], blob, noise)

    def shape_of(self, track_id: int) -> str:
        notes = self.notes.get(track_id)
        return classify_shape(notes.evidence) if notes else "unknown"

    # ---- output ---------------------------------------------------------------------------
    def object_names(self) -> dict[int, str]:
        """'red sphere'; a number is added when two objects look alike."""
        base = {t.id: f"{t.colour} {self.shape_of(t.id)}" for t in self.tracker.tracks}
        names = {}
        for track_id, name in sorted(base.items()):
            same = [i for i, n in sorted(base.items()) if n == name]
            names[track_id] = name if len(same) == 1 else f"{name} {same.index(track_id) + 1}"
        return names

    def description(self) -> dict:
        """This demonstration in the product's format (see task_description.py)."""
        names = self.object_names()

        def name(x) -> str:
            return names.get(int(x), f"object {x}")

        points = []
        for key in self.key_points:
            p = key.point
            points.append({
                "index": p.index, "frame": p.frame, "time_s": round(p.frame * self.p.dt_s, 4),
                "step": key.step, "moved": [name(i) for i in p.moved],
                "positions_m": {name(i): [round(float(v), 4) for v in pos]
                                for i, pos in key.positions_m.items()},
                "relations": {viewer: [[name(r[0]), r[1], *[name(o) for o in r[2:]]]
                                       for r in rels] for viewer, rels in key.relations.items()},
                "absolute_m": {name(i): {v: [round(float(c), 4) for c in xy]
                                         for v, xy in where.items()}
                               for i, where in key.absolute_m.items()},
            })
        return {"viewers": {v.name: round(v.yaw_rad, 6) for v in self.viewers},
                "margin_m": self.p.margin_m, "frames": self.frames,
                "objects": [{"name": names[t.id], "colour": t.colour, "shape": self.shape_of(t.id),
                             "track": t.id} for t in self.tracker.tracks],
                "task_points": points}

    def _message(self, cues: FrameCues, occluded: set[int]) -> dict:
        hand = self.hand
        return {
            "frame": cues.frame, "quiet": cues.quiet, "all_static": cues.all_static,
            "hand_still": cues.hand_still, "occluded": list(cues.occluded),
            "hand": {"seen": hand.seen,
                     "position_m": None if hand.position_m is None else hand.position_m.tolist(),
                     "velocity_m_s": hand.velocity_m_s.tolist()},
            "tracks": [{"id": t.id, "colour": t.colour, "state": t.state, "seen": t.matched,
                        "occluded": t.id in occluded, "position_m": t.position_m.tolist(),
                        "velocity_m_s": t.velocity_m_s.tolist(),
                        "sigma_m": round(t.position_sigma_m(), 5)}
                       for t in self.tracker.tracks],
        }
