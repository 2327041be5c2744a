"""The robot's side of the near-space map: saccades over the table, glance detections merged into
candidates, each candidate foveated in turn (D5.2 section 4.2, Figure 8 left).

Everything here works from rendered eye images, read joints and the robot's own kinematics
(`world.chain`, `world.eye_poses`, `world.camera_intrinsics`); no ground truth.

- Exploration: the head saccades (neck and eyes jump, then one stereo pair is rendered) through a
  grid of gaze directions below the horizon, nearest-first. Each glance is segmented by colour
  and disparity channels (`perception.stereo_objects.detect`) and every object is triangulated.
- Candidates: glance detections of the same colour closer than `merge_radius_m` are one object.
- Foveation: for each candidate (nearest-first from the current gaze), the gaze controller
  centres the candidate's region in both eyes; the region is chosen each step as the detection of
  that colour nearest the current estimate, so a same-coloured neighbour at another depth (split
  off by disparity) is not followed. Once centred over `hold_steps` frames (their mean
  centroids, in the errors the eyes can null: `gaze.fixation_error_px`), the fixation point from the
  head joints (averaged over the hold, encoder noise filtered) is the object's 3-D estimate and
  its head coordinates; size and shape come from the fixating images.
- Foveated objects closer than `merge_radius_m` with one colour are merged: a partly hidden
  object seen as two pieces, or found twice, is reported once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import GazeController, GazeGains, fixation_error_px, solve_eyes, \
    solve_neck
from devstages.control.gaze_loop import EYES, NECK, head_model_from_world
from devstages.perception.camera import project
from devstages.perception.disparity import ChannelSet, StereoGeometry
from devstages.perception.near_space_map import MappedObject, NearSpaceMap
from devstages.perception.proprioception import FilteredJoints
from devstages.perception.shape import classify_shape
from devstages.perception.stereo_alignment import VerticalAlignment
from devstages.perception.stereo_objects import DetectorParams, StereoObject, detect, \
    detect_colour, eye_masks
from devstages.stages.near_space_map.topics import trial_fields


@dataclass(eq=False)
class Candidate:
    colour: str
    points_m: list = field(default_factory=list)
    areas_px: list = field(default_factory=list)
    necks_rad: list = field(default_factory=list)  # neck posture of each sighting

    @property
    def best_neck_rad(self) -> np.ndarray:
        """The neck posture of the clearest sighting: from there both eyes saw it (turned
        further, the robot's own shoulder can block an eye)."""
        return np.asarray(self.necks_rad[int(np.argmax(self.areas_px))], float)

    @property
    def point_m(self) -> np.ndarray:
        w = np.asarray(self.areas_px, float)
        return (np.asarray(self.points_m) * w[:, None]).sum(axis=0) / w.sum()


@dataclass
class Foveation:
    colour: str
    point_m: np.ndarray  # by the head model as it is (head_coords come from it)
    calibrated_m: np.ndarray  # corrected: fixation correction, else learned joint offsets
    neck_rad: np.ndarray
    eyes_rad: np.ndarray
    rgb: tuple
    diameter_px: float
    distance_m: float
    shape: str
    shape_scores: dict
    steps: int
    centred: bool


def merge_candidates(detections: list[StereoObject], radius_m: float,
                     necks_rad: list | None = None) -> list[Candidate]:
    """Greedy clustering by colour and distance to the cluster's running mean (big regions first,
    they are the better estimates)."""
    out: list[Candidate] = []
    necks = necks_rad if necks_rad is not None else [np.zeros(0)] * len(detections)
    order = sorted(range(len(detections)),
                   key=lambda i: (detections[i].touches_border, -detections[i].area_px))
    for i in order:
        d = detections[i]
        best, best_dist = None, radius_m
        for c in out:
            if c.colour != d.colour:
                continue
            dist = float(np.linalg.norm(c.point_m - d.point_m))
            if dist < best_dist:
                best, best_dist = c, dist
        if best is None:
            best = Candidate(d.colour)
            out.append(best)
        best.points_m.append(d.point_m)
        best.areas_px.append(d.area_px * (0.3 if d.touches_border else 1.0))
        best.necks_rad.append(necks[i])
    return out


def drop_strays(fixated: list, radius_m: float) -> list:
    """Drop a foveation that never centred (a one-frame estimate taken where tracking went
    astray, under pixel noise) when one of its colour did centre within `radius_m`: it is that
    object seen badly, not another one."""
    return [f for f in fixated if f.centred or not any(
        g.centred and g.colour == f.colour and np.linalg.norm(g.point_m - f.point_m) < radius_m
        for g in fixated)]


class NearSpaceMapper:
    """Builds a NearSpaceMap of whatever is on the table now."""

    def __init__(self, world, params, arm_head_map, coverage, calibration, palette: dict,
                 correction=None) -> None:
        self.world, self.p = world, params
        self.map_product = arm_head_map
        self.coverage = coverage
        self.calibration = calibration
        self.correction = correction  # FixationCorrection of the believed points, or None
        self.palette = palette
        self.head = head_model_from_world(world)
        self.steps_per_control = max(1, int(round(params.control_period_s / world.dt_s)))
        self.controller = GazeController(self.head, self.steps_per_control * world.dt_s,
                                         GazeGains(neck_gain=params.neck_gain))
        left, right = self.head.eye_poses(self.head.neck_rest_rad, self.head.eyes_rest_rad)
        self.origin_m = 0.5 * (left[:3, 3] + right[:3, 3])
        self.baseline_m = float(np.linalg.norm(left[:3, 3] - right[:3, 3]))
        self.channels = ChannelSet.uniform_in_disparity(
            params.channel_near_m, params.channel_far_m, params.channel_step_px,
            self.head.intr_left, self.baseline_m)
        self.detector = DetectorParams(min_area_px=params.min_area_px)
        self.images_rendered = 0
        self.alignment = VerticalAlignment()  # learned from every glance, kept across scenes
        # encoder noise: head angles are the readings filtered with the commands sent
        self.filtered_head = FilteredJoints(world, (NECK, EYES))

    def _head_joints(self) -> tuple[np.ndarray, np.ndarray]:
        return self.filtered_head.read()

    def _run(self, steps: int) -> None:
        """Let the world run, reading the head joints every few steps (the filter averages the
        encoder noise over the readings while the head holds still)."""
        for _ in range(max(1, steps // 2)):
            self.world.step(2)
            self._head_joints()

    # ---- senses ---------------------------------------------------------------------------
    def _look(self):
        q_neck, q_eyes = self._head_joints()
        images = self.world.render_eyes()
        self.images_rendered += 1
        left, right = self.head.eye_poses(q_neck, q_eyes)
        geometry = self.alignment.apply(StereoGeometry(left, right, self.head.intr_left,
                                                       self.head.intr_right))
        return images, geometry, q_neck, q_eyes

    def _saccade(self, point_m, neck_rad=None) -> None:
        """Neck and eyes jump to fixate a point (the neck to `neck_rad` if given, else pointing
        at it); wait until the joints read the posture."""
        q_neck, _ = self._head_joints()
        neck = solve_neck(self.head, point_m, q_neck) if neck_rad is None else \
            np.asarray(neck_rad, float)
        eyes = solve_eyes(self.head, point_m, neck, self.head.eyes_rest_rad)
        self.world.command_joints(NECK, neck)
        self.world.command_joints(EYES, eyes)
        for _ in range(int(self.p.saccade_timeout_s / self.world.dt_s / 4)):
            self._run(4)
            q_neck, q_eyes = self._head_joints()
            err = max(np.max(np.abs(q_neck - neck)), np.max(np.abs(q_eyes - eyes)))
            if err < 0.01:
                break
        self._run(self.steps_per_control)  # settle: the filter folds in a few more readings

    def gaze_points(self) -> np.ndarray:
        """Fixation points of the exploration glances, nearest-first from straight ahead."""
        p = self.p
        pts = []
        for el in p.explore_elevations_rad:
            for az in p.explore_azimuths_rad:
                d = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                              math.sin(el)])
                pts.append(self.origin_m + p.explore_distance_m * d)
        return np.array(pts)

    # ---- exploration ------------------------------------------------------------------------
    def explore(self, ctx, trial) -> list[Candidate]:
        glances = []
        for i, point in enumerate(self.gaze_points()):
            self._saccade(point)
            images, geometry, q_neck, q_eyes = self._look()
            masks = eye_masks(images, self.palette, self.detector)
            seen = detect(images, geometry, self.channels, self.palette, self.detector,
                          masks=masks)
            self.alignment.observe(masks, geometry)
            glances.append([images, masks, geometry, q_neck, q_eyes, seen])
            ctx.log_images("eyes", images)
        for glance in glances:  # a glance seen before the alignment was learned: see it again
            images, masks, geometry = glance[:3]
            if abs(geometry.right_offset_px[1] - self.alignment.offset_px) > 0.5:
                glance[2] = self.alignment.apply(geometry)
                glance[5] = detect(images, glance[2], self.channels, self.palette,
                                   self.detector, masks=masks)
        detections, necks = [], []
        for i, (*_, q_neck, q_eyes, seen) in enumerate(glances):
            detections.extend(seen)
            necks.extend([q_neck] * len(seen))
            ctx.log("detections", {**trial_fields(trial), "phase": "explore", "glance": i,
                                   "neck_rad": q_neck.tolist(), "eyes_rad": q_eyes.tolist(),
                                   "objects": [d.message() for d in seen]})
        ctx.log("stereo_alignment", {**trial_fields(trial), **self.alignment.message()})
        return merge_candidates(detections, self.p.merge_radius_m, necks)

    # ---- foveation --------------------------------------------------------------------------
    def foveate(self, ctx, trial, candidate: Candidate) -> Foveation | None:
        p, world, head = self.p, self.world, self.head
        self.controller.reset()
        estimate = candidate.point_m.copy()
        self._saccade(estimate, candidate.best_neck_rad)
        centred, misses, hold = False, 0, []
        last = None
        step = 0
        for step in range(p.max_fixation_steps):
            images, geometry, q_neck, q_eyes = self._look()
            uv, depth = project(estimate, geometry.left_pose, head.intr_left)
            found = detect_colour(images, geometry, self.channels, candidate.colour,
                                  self.palette, self.detector,
                                  near_left_px=uv[0] if depth[0] > 0 else None,
                                  radius_px=p.track_radius_m * head.intr_left.fx_px
                                  / max(float(depth[0]), 0.05))
            near = [d for d in found
                    if np.linalg.norm(d.point_m - estimate) < p.track_radius_m]
            obj = min(near, key=lambda d: np.linalg.norm(d.point_m - estimate)) if near else None
            if obj is None:
                misses += 1
                if misses > 2:
                    break
                cmd = self.controller.step(q_neck, q_eyes, None, None)
            else:
                misses = 0
                estimate = obj.point_m
                last = (obj, images)
                uv_l, uv_r = obj.left.centroid_px, obj.right_centroid_px
                hold = (hold + [(obj, images, q_neck, q_eyes)])[-p.hold_steps:]
                err = self._hold_error_px(hold)
                cmd = self.controller.step(q_neck, q_eyes, uv_l, uv_r)
                ctx.log("detections", {**trial_fields(trial), "phase": "foveate", "step": step,
                                       "error_px": float(err), **obj.message()})
                if len(hold) >= p.hold_steps and err <= p.fixation_tolerance_px:
                    centred = True
                    break
            if cmd.mode == "search":
                break
            world.command_joints(NECK, cmd.q_neck_rad)
            world.command_joints(EYES, cmd.q_eyes_rad)
            self._run(self.steps_per_control)
        if last is None:
            return None
        frames = hold if centred else [(last[0], last[1], *self._head_joints())]
        return self._measure_fixated(candidate.colour, frames, step + 1, centred)

    def _hold_error_px(self, hold: list) -> float:
        """Fixation error of the hold's mean centroids: under pixel noise a blob's centroid
        jitters by a pixel or two from frame to frame while the eyes hold still, so the robot
        judges its fixation over the hold (`hold_steps` frames), not frame by frame."""
        uv_left = np.mean([o.left.centroid_px for o, *_ in hold], axis=0)
        uv_right = np.mean([o.right_centroid_px for o, *_ in hold], axis=0)
        return fixation_error_px(uv_left, uv_right, self.head.intr_left, self.head.intr_right)

    def _measure_fixated(self, colour, frames, steps, centred) -> Foveation:
        """The object's estimate from the fixating frames: triangulated centroids with the head
        joints read at each frame, averaged (encoder noise is independent between readings)."""
        head = self.head
        points = [head.triangulate(o.left.centroid_px, o.right_centroid_px, qn, qe).point_m
                  for o, _, qn, qe in frames]
        cal = self.calibration
        calibrated = np.mean([head.triangulate(o.left.centroid_px, o.right_centroid_px,
                                               cal.neck(qn), cal.eyes(qe)).point_m
                              for o, _, qn, qe in frames], axis=0)
        if self.correction is not None and self.correction.samples:
            # fitted on the head model's own points: it replaces the look offsets
            calibrated = self.correction.apply(np.mean(points, axis=0))
        neck = np.mean([f[2] for f in frames], axis=0)
        eyes = np.mean([f[3] for f in frames], axis=0)
        point = np.mean(points, axis=0)
        obj, images = frames[-1][0], frames[-1][1]
        diameter = float(np.mean([0.5 * (o.left.diameter_px + o.right.diameter_px)
                                  for o, *_ in frames]))
        left_pose, right_pose = head.eye_poses(neck, eyes)
        distance = float(np.linalg.norm(point - 0.5 * (left_pose[:3, 3] + right_pose[:3, 3])))
        # pixel noise is independent between frames: the fixating frames' mean image shades
        # flat faces flat again (the eyes hold still on the object)
        mean_left = np.mean([f[1]["left"].astype(np.float32) for f in frames], axis=0)
        shape, scores = classify_shape(obj.left.mask, mean_left)
        return Foveation(colour, point, calibrated, neck, eyes, obj.left.mean_rgb(images["left"]),
                         diameter,
                         distance, shape, scores, steps, centred)

    # ---- the whole map ----------------------------------------------------------------------
    def map_scene(self, ctx, trial) -> NearSpaceMap:
        images_before = self.images_rendered
        candidates = self.explore(ctx, trial)
        fixated: list[Foveation] = []
        current = self.gaze_points()[-1]
        remaining = list(candidates)
        while remaining:  # nearest candidate next: short saccades
            cand = min(remaining, key=lambda c: float(np.linalg.norm(c.point_m - current)))
            remaining.remove(cand)
            if any(f.colour == cand.colour and
                   np.linalg.norm(f.point_m - cand.point_m) < self.p.merge_radius_m
                   for f in fixated):
                continue  # already foveated through another candidate
            fov = self.foveate(ctx, trial, cand)
            if fov is None:
                continue
            current = fov.point_m
            dup = [f for f in fixated if f.colour == fov.colour and
                   np.linalg.norm(f.point_m - fov.point_m) < self.p.merge_radius_m]
            if dup:
                if fov.centred and not dup[0].centred:
                    fixated[fixated.index(dup[0])] = fov
                continue
            fixated.append(fov)
        fixated = drop_strays(fixated, 2.0 * self.p.track_radius_m)
        objects = [self._mapped(i, f) for i, f in enumerate(fixated)]
        result = NearSpaceMap(objects)
        ctx.log("near_space_map", {**trial_fields(trial), **result.to_json(),
                                   "candidates": len(candidates),
                                   "images": self.images_rendered - images_before})
        return result

    def _mapped(self, i: int, f: Foveation) -> MappedObject:
        """head_coords are the head model's own (the arm-head map was learned in them);
        position_m uses the head joint offsets learned by looking at the own hand."""
        frame = self.map_product.frame
        coords = frame.coords(f.point_m)
        point = f.calibrated_m
        margin = float(self.coverage.margin_m(point + [0.0, 0.0, self.p.reach_lift_m]))
        f_px = self.head.intr_left.fx_px
        return MappedObject(
            id=i, colour=f.colour, rgb=tuple(round(v, 1) for v in f.rgb), shape=f.shape,
            head_coords=tuple(float(v) for v in coords),
            head_rad=tuple(float(v) for v in f.neck_rad),
            eyes_rad=tuple(float(v) for v in f.eyes_rad),
            position_m=tuple(float(v) for v in point),
            apparent_size_px=round(f.diameter_px, 2),
            size_m=round(f.diameter_px * f.distance_m / f_px, 4),
            reachable=bool(margin > 0.0),
            reach_margin=round(margin, 4) if math.isfinite(margin) else float("nan"),
            extra={"foveation_steps": f.steps, "centred": bool(f.centred),
                   "distance_m": round(f.distance_m, 4),
                   "position_head_model_m": [round(float(v), 4) for v in f.point_m],
                   "shape_scores": {k: round(v, 3) for k, v in f.shape_scores.items()}})
