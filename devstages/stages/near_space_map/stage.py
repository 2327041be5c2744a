"""Stage `near_space_map`: explore the table with saccades, segment the objects by colour and
disparity channels, foveate each in turn and memorise it in head coordinates, reachable or not
(D5.2 section 4.2, Figure 8 left).

Each trial the experimenter sets up a random scene (3 to 6 pool objects painted random palette
colours, some partly hidden behind others, some beyond the arm-head map's coverage); the robot
maps it (`explore.NearSpaceMapper`) and the map is scored against ground truth
(`trials`). After the trials the robot maps the scene as configured (world.reset
state) and provides that map as the `near_space_map` product, so the reaching stages act on what
is really on the table.

Logged (topics under /<label>/): `eyes/left`, `eyes/right` (at log.image_hz); `detections`
(every glance and foveation step: colour, centroids, disparity channel, 3-D estimate); `scene`
(the true set-up of a trial); `near_space_map` (each map built); `trial` (its score).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from devstages.core.stage import Stage, param
from devstages.perception.near_space_map import NearSpaceMap
from devstages.control.gaze_loop import head_model_from_world
from devstages.perception.head_calibration import FixationCorrection, correction_from_babbling
from devstages.perception.reachability import babbled_palm_coverage
from devstages.stages.near_space_map import reach_check, trials as trials
from devstages.stages.near_space_map.calibrate import look_at_own_hand
from devstages.stages.near_space_map.explore import NearSpaceMapper
from devstages.stages.near_space_map.topics import TOPICS


@dataclass(frozen=True)
class NearSpaceMapParams:
    scenes: int = param(12, min=0, max=1000, help="randomized scenes mapped and scored")
    objects_per_scene: tuple[int, ...] = param((3, 6), max=20, help="objects per scene (min, max)")
    colours: tuple[str, ...] = param(
        ("red", "green", "blue", "yellow", "orange", "purple", "cyan"),
        help="palette the scenes are painted from and the robot looks for (not the hand "
             "marker's magenta; white is left out: it is unsaturated like the room and the "
             "robot's grey body, so chromaticity cannot find it)")
    distinct_colours: bool = param(True, help="no two objects of a scene share a colour (D5.2's "
                                              "assumption: 'different objects are "
                                              "assumed to have different colours')")
    pool: tuple[str, ...] = param((), help="scene objects the scenes are made of (empty: every "
                                           "scene object except `exclude`)")
    exclude: tuple[str, ...] = param(("target",), help="scene objects never used (hidden)")
    table_x_m: tuple[float, ...] = param((0.2, 0.6), unit="m",
                                         help="placement range along x (forward)")
    table_y_m: tuple[float, ...] = param((-0.32, 0.32), unit="m",
                                         help="placement range along y (left)")
    behind_probability: float = param(0.35, min=0.0, max=1.0,
                                      help="chance that an object is put behind another one")
    reachable_fraction: float = param(0.4, min=0.0, max=1.0,
                                      help="share of objects the experimenter puts where the "
                                           "arm truly reaches (the rest fall where they fall)")
    min_gap_m: float = param(0.01, min=0.0, unit="m", help="least gap between two objects")
    reachable_borderline_m: float = param(
        0.01, min=0.0, unit="m", help="report only: reachable_borderline_objects counts the "
        "matched objects whose centre lies this close to the edge of the true babbled region "
        "(every object counts in reachable_accuracy)")
    reach_checks_per_class: int = param(
        1, min=0, max=100, help="reachability tested by reaching: per scene, this many matched objects "
        "judged reachable and as many judged unreachable (when the scene has them) are reached "
        "for through the arm-head map, in physics; 0: no reaches")
    reach_check_tolerance_m: float = param(
        0.03, min=0.0, unit="m", help="a reach for an object reached it when the true palm "
        "ended this close to its true surface (centre less half its largest extent)")
    match_radius_m: float = param(0.05, min=0.005, unit="m",
                                  help="scoring: a mapped object further from a true one of "
                                       "its colour is a false detection")
    explore_azimuths_rad: tuple[float, ...] = param(
        (-0.6, 0.0, 0.6), unit="rad", help="gaze azimuths of the exploration saccades")
    explore_elevations_rad: tuple[float, ...] = param(
        (-0.75, -0.45), unit="rad", help="gaze elevations of the exploration saccades")
    explore_distance_m: float = param(0.45, min=0.1, unit="m",
                                      help="distance of the exploration fixation points")
    channel_near_m: float = param(0.15, min=0.05, unit="m", help="nearest disparity channel")
    channel_far_m: float = param(1.5, min=0.2, unit="m", help="farthest disparity channel")
    channel_step_px: float = param(1.0, min=0.25, unit="px",
                                   help="disparity between neighbouring channels")
    min_area_px: int = param(4, min=1, max=1048576, unit="px",
                             help="smallest colour region considered")
    merge_radius_m: float = param(0.035, min=0.0, unit="m",
                                  help="two sightings of one colour closer than this are one "
                                       "object")
    track_radius_m: float = param(0.06, min=0.005, unit="m",
                                  help="while foveating, the region followed must lie this "
                                       "close to the current estimate")
    control_period_s: float = param(0.04, min=0.005, max=0.5, unit="s",
                                    help="time between two eye images while foveating")
    neck_gain: float = param(0.0, min=0.0, max=1.0,
                             help="neck's share of each foveation step (0: the eyes foveate "
                                  "from the glance posture that saw the object best; turned "
                                  "further the robot's own shoulder can block an eye)")
    fixation_tolerance_px: float = param(1.0, min=0.0, unit="px",
                                         help="centroid error counted as foveated")
    hold_steps: int = param(3, min=1, max=100000, help="foveated frames averaged for the estimate")
    max_fixation_steps: int = param(20, min=2, max=100000, help="control steps allowed per object")
    saccade_timeout_s: float = param(1.0, min=0.05, unit="s", help="time allowed per saccade")
    reach_lift_m: float = param(0.01, min=0.0, unit="m",
                                help="reachability: the palm is aimed this far above the "
                                     "object's centre")
    calibration_looks: int = param(0, min=0, max=10000,
                                   help="looks at the own hand (at babbled postures spread over "
                                        "the arm-head map) to learn offsets of the head joint "
                                        "readings before mapping; 0: none. Under model error the "
                                        "looks reduce the 3-D error, but on an exact model they "
                                        "add the marker's own centroid bias: off by "
                                        "default. Ignored while self_calibration (which does "
                                        "better) is on")
    self_calibration: bool = param(True, help="fit a correction of the head model's fixation "
                                   "coordinates (azimuth/elevation/vergence offsets, vergence "
                                   "scale = eye baseline, origin) to every babbled pair of the "
                                   "arm-head map, the hand's place by the own arm model: no "
                                   "extra images. Each parameter is a physical error of "
                                   "the head model, so the correction holds beyond the hand's "
                                   "reach; on an exact model it is about the identity")
    coverage_k: int = param(5, min=1, max=1000, help="reachability: k-th nearest babbled point")
    coverage_slack_m: float = param(0.02, min=0.0, unit="m",
                                    help="reachability: distance allowed beyond the babbled "
                                         "points' own spacing")
    arm_rest_rad: tuple[float, ...] = param(
        (0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
        help="arm posture while mapping (hanging down, out of sight)")
    reach_start_rad: tuple[float, ...] = param(
        (0.3, 0.9, 0.5, 2.0, 0.0, 0.0), unit="rad",
        help="arm posture a reach for a reachability check starts from: raised to the right "
             "above the table, as the reaching stages start (a hanging arm would catch the "
             "table's edge from below)")


class NearSpaceMapStage(Stage):
    name = "near_space_map"
    topics = TOPICS
    Params = NearSpaceMapParams
    requires = ("arm_head_map",)
    provides = ("near_space_map",)
    robot_needs = {"groups": ("head", "eyes", "arm"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand", "hand_marker")}
    default_gate = {"detection_recall": {"min": 0.9}, "detection_precision": {"min": 0.9},
                    "localization_error_cm": {"max": 2.0}, "reachable_accuracy": {"min": 0.9}}
    summary = "saccade over the table, segment objects by colour and disparity, foveate each, " \
              "map them in head coordinates"

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        from devstages.config.errors import did_you_mean
        from devstages.palette import COLOURS, HAND_MARKER_COLOUR

        problems = []
        names = [o.name for o in scene.objects]
        lo_hi = params.objects_per_scene
        if len(lo_hi) != 2 or lo_hi[0] < 1 or lo_hi[0] > lo_hi[1]:
            problems.append(("objects_per_scene", f"expected (min, max) with 1 <= min <= max, "
                             f"got {list(lo_hi)}"))
        for name in list(params.pool) + list(params.exclude):
            if name not in names and name in params.pool:
                problems.append(("pool", f"the scene has no object '{name}'"
                                 + did_you_mean(name, names)))
        pool = _pool(params, names)
        if len(lo_hi) == 2 and params.scenes > 0 and len(pool) < lo_hi[-1]:
            problems.append(("objects_per_scene", f"scenes of up to {lo_hi[-1]} objects need "
                             f"as many pool objects; the scene has {len(pool)} "
                             f"({', '.join(pool) or 'none'}): add objects to scene.objects "
                             "(they may be parked off the table) or lower the maximum"))
        for colour in params.colours:
            if colour not in COLOURS:
                problems.append(("colours", f"unknown colour '{colour}'"
                                 + did_you_mean(colour, COLOURS)))
            elif colour == HAND_MARKER_COLOUR:
                problems.append(("colours", f"'{colour}' is the robot's hand marker"))
        if params.distinct_colours and len(params.colours) < (lo_hi[-1] if lo_hi else 0):
            problems.append(("colours", f"{len(params.colours)} colours cannot paint "
                             f"{lo_hi[-1]} objects distinct"))
        for key in ("table_x_m", "table_y_m"):
            v = getattr(params, key)
            if len(v) != 2 or v[0] > v[1]:
                problems.append((key, f"expected (min, max), got {list(v)}"))
        if not params.explore_azimuths_rad or not params.explore_elevations_rad:
            problems.append(("explore_azimuths_rad", "the exploration needs at least one "
                             "azimuth and one elevation"))
        if params.channel_near_m >= params.channel_far_m:
            problems.append(("channel_near_m", f"{params.channel_near_m} is not nearer than "
                             f"channel_far_m {params.channel_far_m}"))
        if "arm" in robot.groups and len(params.arm_rest_rad) != len(robot.groups["arm"].joints):
            problems.append(("arm_rest_rad", f"expected {len(robot.groups['arm'].joints)} "
                             f"values (one per arm joint), got {len(params.arm_rest_rad)}"))
        for group in ("head", "eyes"):
            if group not in robot.groups:
                problems.append(("explore_azimuths_rad", f"robot '{robot.name}' has no joint "
                                 f"group '{group}'"))
        return problems

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("detection_recall", "detection_precision", "localization_error_cm",
                "localization_error_p90_cm", "reachable_accuracy", "reachable_borderline_objects",
                "reachability_confirmed_rate", "reachability_checks_in",
                "reachability_confirmed_in", "reachability_checks_out",
                "reachability_confirmed_out", "shape_accuracy",
                "size_error_cm", "objects_total", "scenes", "hidden_objects", "hidden_found",
                "reachable_objects", "configured_objects", "configured_recall",
                "images_rendered", "images_per_object") + cls._calibration_metric_names(params)

    @staticmethod
    def _calibration_metric_names(params) -> tuple[str, ...]:
        """The residuals of whichever calibration these params make the robot fit: the hand
        looks' (`calibration_looks` without `self_calibration`) or the babbling correction's; a
        residual of a fit not made is not a metric (never a stand-in number)."""
        if params.self_calibration:
            return ("correction_residual_cm", "correction_residual_before_cm")
        if params.calibration_looks > 0:
            return ("calibration_residual_cm", "calibration_residual_before_cm")
        return ()

    @classmethod
    def metric_help(cls):
        return {
            "detection_recall": "true objects matched by a mapped one of their colour within "
                                "match_radius_m, pooled over scenes",
            "detection_precision": "mapped objects that match a true one",
            "localization_error_cm": "mean 3-D distance, mapped estimate to true centre",
            "localization_error_p90_cm": "90th percentile of the same",
            "reachable_accuracy": "matched objects classified reachable exactly when the true "
                                  "object lies in the true babbled region (every one counts)",
            "reachable_borderline_objects": "matched objects within reachable_borderline_m of "
                                            "the region's edge (they count like any other)",
            "reachability_confirmed_rate": "of the objects reached for (a sample of both "
                                           "judgements), the fraction whose reach agreed: "
                                           "judged reachable and the palm got within "
                                           "reach_check_tolerance_m, or judged unreachable "
                                           "and it did not",
            "reachability_checks_in": "objects judged reachable that were reached for",
            "reachability_confirmed_in": "of those, how many the palm reached",
            "reachability_checks_out": "objects judged unreachable that were reached for",
            "reachability_confirmed_out": "of those, how many the palm did not reach",
            "shape_accuracy": "matched objects given their true shape (not gated)",
            "size_error_cm": "mean |estimated - true| size (diameter or edge)",
            "objects_total": "true objects over all scenes",
            "hidden_objects": "objects at least 10 % hidden behind a nearer one (left eye, "
                              "head at home)",
            "hidden_found": "how many of those were found",
            "reachable_objects": "matched objects that are truly reachable",
            "configured_objects": "objects in the provided map of the configured scene",
            "configured_recall": "recall on the configured scene",
            "images_rendered": "stereo pairs rendered (hand looks, exploration, foveation)",
            "calibration_residual_cm": "rms 3-D residual of the head calibration's fit on the "
                                       "hand looks (before: without it)",
            "images_per_object": "stereo pairs per true object",
            "correction_residual_cm": "rms 3-D residual of the fixation correction's fit on the "
                                      "babbled pairs (before: the head model alone); -1 if off",
        }

    def __init__(self, params: NearSpaceMapParams, ctx) -> None:
        super().__init__(params, ctx)
        self.mapper: NearSpaceMapper | None = None
        self.checks: list[dict] = []

    def _prepare(self, ctx) -> None:
        from devstages.palette import COLOURS

        p, world = self.params, ctx.world
        self.arm_head_map = ctx.products["arm_head_map"]
        # reachable: the palm's babbled region (own arm model) covers the object
        self.coverage = babbled_palm_coverage(self.arm_head_map, world.chain("hand"),
                                              k=p.coverage_k, slack_m=p.coverage_slack_m)
        for name in p.exclude:  # e.g. the vergence target: not part of the near space
            if name in world.experimenter.object_names():
                world.experimenter.hide(name)
        head = head_model_from_world(world)
        looks = dataclasses.replace(p, calibration_looks=0) if p.self_calibration else p
        self.calibration, self.calibration_images = look_at_own_hand(ctx, head,
                                                                     self.arm_head_map, looks)
        self.correction = self._fit_correction(ctx)
        palette = {c: COLOURS[c] for c in p.colours}
        self.mapper = NearSpaceMapper(world, p, self.arm_head_map, self.coverage,
                                      self.calibration, palette, self.correction)
        self.pool = _pool(p, world.experimenter.object_names())

    def run(self, ctx, attempt: int) -> dict[str, float]:
        p, world = self.params, ctx.world
        if self.mapper is None:
            self._prepare(ctx)
        mapper = self.mapper
        images_before = mapper.images_rendered - self.calibration_images
        self.calibration_images = 0
        configured = [n for n in world.experimenter.object_names() if n not in p.exclude]
        if "arm" in world.groups:
            world.set_joints("arm", np.array(p.arm_rest_rad))
        true_coverage = trials._score_true_coverage(world, self.arm_head_map, p)
        scores = self._map_random_scenes(ctx, true_coverage)
        final, configured_score = self._map_configured_scene(ctx, configured, true_coverage)
        ctx.provide("near_space_map", final)
        self._plot(ctx, final, scores)
        metrics = trials.pooled_metrics(scores, p.reachable_borderline_m) if scores else \
            trials.pooled_metrics([configured_score], p.reachable_borderline_m)
        metrics.update(reach_check.pooled_checks(self.checks))
        images = mapper.images_rendered - images_before
        metrics.update({
            "scenes": float(p.scenes),
            "configured_objects": float(len(final)),
            "configured_recall": configured_score["tp"] / max(configured_score["true"], 1),
            "images_rendered": float(images),
            "images_per_object": images / max(metrics["objects_total"], 1.0),
            "calibration_residual_cm": _cm(self.calibration.residual_m),
            "calibration_residual_before_cm": _cm(self.calibration.residual_before_m),
            "correction_residual_cm": _cm(self.correction.residual_m),
            "correction_residual_before_cm": _cm(self.correction.residual_before_m),
        })
        return {k: float(metrics[k]) for k in self.metric_names(p)}

    def _map_random_scenes(self, ctx, true_coverage) -> list[dict]:
        """`scenes` random scenes of the pool's objects, each mapped and scored."""
        p, world, mapper = self.params, ctx.world, self.mapper
        scores, self.checks = [], []
        for scene in range(p.scenes):
            placed = trials._setup_trial_scene(world, ctx.rng, self.pool, p, mapper.origin_m,
                                               true_coverage)
            self._setup_trial_truth(world, placed, true_coverage, p.reach_lift_m)
            ctx.log("scene", {"trial": scene, "objects": [
                {"name": o.name, "colour": o.colour, "shape": o.shape,
                 "position_m": o.position_m.round(4).tolist(), "behind": o.behind,
                 "hidden_fraction": round(o.hidden_fraction, 3), "reachable": o.reachable}
                for o in placed]})
            smap = mapper.map_scene(ctx, scene)
            ctx.log_beliefs("near_space_map", _map_beliefs(smap))
            score = trials._score_scene(placed, smap, p.match_radius_m)
            scores.append(score)
            ctx.log("trial", {"trial": scene, **score})
            self._check_by_reaching(ctx, scene, score, smap)
            pooled = trials.pooled_metrics(scores, p.reachable_borderline_m)
            ctx.progress(scene + 1, p.scenes, detection_recall=pooled["detection_recall"],
                         localization_error_cm=pooled["localization_error_cm"])
        return scores

    def _check_by_reaching(self, ctx, scene: int, score: dict, smap) -> None:
        """Reach for a sample of the scene's objects judged in and out of reach; the truth
        says whether the palm got there."""
        p, world = self.params, ctx.world
        if p.reach_checks_per_class == 0 or "arm" not in world.groups:
            return
        # its own random stream: the scenes after it are those of a run without reaches
        rng = np.random.default_rng([_stage_seed(ctx), scene])
        sample = reach_check._setup_reach_sample(rng, score["matches"], smap.objects,
                                                 p.reach_checks_per_class)
        for match, obj in sample:
            reach_check._setup_arm(world, p.reach_start_rad)
            reach_check.reach_for(world, self.arm_head_map, obj, p.reach_lift_m,
                                  p.control_period_s)
            distance = reach_check._score_reach(world, match["true"])
            check = {"trial": scene, "object": match["true"], "mapped_id": obj.id,
                     "judged_reachable": bool(obj.reachable),
                     "truly_reachable": bool(match["reach_true"]),
                     "distance_cm": round(100.0 * distance, 2),
                     "confirmed": reach_check.confirmed(obj.reachable, distance,
                                                        p.reach_check_tolerance_m)}
            self.checks.append(check)
            ctx.log("reach_check", check)
            reach_check._setup_arm(world, p.arm_rest_rad)

    def _map_configured_scene(self, ctx, configured: list[str], true_coverage):
        """The scene as configured (for the stages that act on it) mapped and scored: (the
        map, its score)."""
        p, world, exp = self.params, ctx.world, ctx.world.experimenter
        for name in self.pool:
            exp.restore_colour(name)
        world.reset(_stage_seed(ctx))
        for name in p.exclude:
            if name in exp.object_names():
                exp.hide(name)
        if "arm" in world.groups:
            world.set_joints("arm", np.array(p.arm_rest_rad))
        world.step(int(round(0.2 / world.dt_s)))
        final = self.mapper.map_scene(ctx, "configured")
        ctx.log_beliefs("near_space_map", _map_beliefs(final))
        visible = [n for n in configured if _measure_on_table(world, n)]
        configured_score = trials._score_configured_scene(world, final, visible,
                                                          p.match_radius_m, true_coverage,
                                                          p.reach_lift_m)
        ctx.log("trial", {"configured": True, **configured_score})
        return final, configured_score

    def _fit_correction(self, ctx) -> FixationCorrection:
        """The babbled pairs: the head model's believed marker point and where the own arm
        chain puts the marker at that posture."""
        ahm, world = self.arm_head_map, ctx.world
        if not self.params.self_calibration or ahm.samples == 0 or "arm" not in world.groups:
            return FixationCorrection.identity(ahm.frame)
        correction = correction_from_babbling(ahm, world.chain("hand_marker"))
        ctx.log("fixation_correction", correction.as_dict())
        return correction

    @staticmethod
    def _setup_trial_truth(world, placed, true_coverage, lift_m) -> None:
        trials._setup_trial_hidden_fractions(world, placed)
        for obj in placed:
            obj.reach_margin_m = trials._score_reach_margin(true_coverage, obj.position_m, lift_m)
            obj.reachable = obj.reach_margin_m > 0.0

    def _plot(self, ctx, final: NearSpaceMap, scores) -> None:
        from devstages.stages.near_space_map.plots import plot_map
        plot_map(ctx, final, self.arm_head_map, self.coverage, scores)


def _cm(value_m: float) -> float:
    return 100.0 * value_m


def _pool(params, names) -> list[str]:
    if params.pool:
        return [n for n in params.pool if n in names]
    return [n for n in names if n not in params.exclude]


def _measure_on_table(world, name) -> bool:
    """Whether a configured object is on the table (parked pool objects are not): scoring of
    the configured scene only."""
    top = world.experimenter.table_top_z_m()
    z = float(world.truth.object_position(name)[2])
    return top is not None and top - 0.01 <= z <= top + 0.5


def _stage_seed(ctx) -> int:
    from devstages.core.context import stage_seed
    return stage_seed(ctx.run_seed, ctx.stage_index)


def _map_beliefs(smap) -> list[dict]:
    """The map's objects for the log's 3-D scene (ctx.log_beliefs), beside the true objects."""
    return [{"id": o.id, "position_m": o.position_m, "size_m": o.size_m, "colour": o.colour,
             "shape": o.shape, "label": f"map {o.id}: {o.colour} {o.shape}"
             + ("" if o.reachable else " (out of reach)")} for o in smap.objects]
