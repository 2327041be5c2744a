"""Stage `vergence`: find a coloured target in both eye images, fixate it, pursue it when it moves.

Table 1's first capability (D5.2 section 4.1). The robot works from the rendered images only
(colour blob centroids) and its own head kinematics; ground truth is read only to score.
Each trial: the experimenter places the target at random in the near space, the robot searches
and fixates until its own centroids sit within tolerance for a few steps, then (for a fraction of
the trials) the target moves on a circle and the robot pursues it.

Sensing is imperfect (configs/pathway_realistic.yaml): the Fixator filters encoder noise with
the commands it sent (perception/proprioception.py), and gaze aims each image's centre, so
fixation stays closed-loop on pixels whatever the robot's head model gets wrong. What the
metrics measure: the pixel errors (fixation_error_px, pursuit_error_px, the gates: Table 1's
"vergence" and "object foveation/tracking") are scored with the TRUE eye poses and intrinsics
and do not depend on the robot's model; `true_depth_error_cm` says whether the true eyes verge
on the target; `depth_error_cm` is where the robot BELIEVES it fixates (its own head model), so
it carries the model error and is reported, not gated (D5.2 claims no depth accuracy).

Logged (topics under /<label>/): `eyes/left`, `eyes/right` (images at log.image_hz); `gaze` (every
control step: phase, mode track/mono/coast/search, centroids and blob areas, neck and eye angles,
the robot's 3-D target estimate, the true image error); `trial` (target, errors, settle steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devstages.control.gaze import GazeGains
from devstages.control.gaze_loop import Fixator
from devstages.core.stage import Stage, param
from devstages.config.scene_checks import held_target_problems
from devstages.perception.camera import pixel_ray, project
from devstages.perception.stereo import closest_point_of_rays
from devstages.stages.vergence.plots import plot_fixation
from devstages.stages.vergence.topics import TOPICS


@dataclass(frozen=True)
class VergenceParams:
    trials: int = param(20, min=1, max=10000, help="number of target placements")
    target: str = param("target", help="scene object fixated (a kinematic, coloured sphere)")
    distance_range_m: tuple[float, ...] = param(
        (0.2, 0.8), unit="m", help="target distance from the eyes' midpoint (min, max)")
    azimuth_range_rad: tuple[float, ...] = param(
        (-0.7, 0.7), unit="rad", help="target direction left/right of straight ahead (min, max)")
    elevation_range_rad: tuple[float, ...] = param(
        (-0.9, 0.1), unit="rad", help="target direction above the eyes' horizontal (min, max)")
    table_clearance_m: float = param(0.05, min=0.0, unit="m",
                                     help="least height of the target's centre above the table")
    moving_fraction: float = param(0.5, min=0.0, max=1.0,
                                   help="fraction of trials whose target then moves (pursuit)")
    pursuit_speed_m_s: float = param(0.1, min=0.0, max=1.0, unit="m/s",
                                     help="speed of a moving target along its circle")
    pursuit_radius_m: float = param(0.05, min=0.005, max=0.3, unit="m",
                                    help="radius of the moving target's circle")
    pursuit_steps: int = param(40, min=1, max=100000,
                               help="control steps of pursuit per moving trial")
    control_period_s: float = param(0.04, min=0.005, max=0.5, unit="s",
                                    help="time between two eye images / gaze commands")
    max_settle_steps: int = param(60, min=2, max=100000,
                                  help="control steps allowed to find and fixate")
    hold_steps: int = param(4, min=1, max=100000,
                            help="consecutive steps within tolerance that end a fixation")
    settle_tolerance_px: float = param(1.0, min=0.0, unit="px",
                                       help="centroid distance from the image centre counted "
                                            "as fixated")
    neck_gain: float = param(0.2, min=0.0, max=1.0,
                             help="fraction of the neck's pointing error removed per step")
    arm_rest_rad: tuple[float, ...] = param(
        (0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
        help="arm posture during the trials (hanging down, out of the near space)")


def _range_problems(key: str, values, low: float, high: float, why: str,
                    above_low: bool = False) -> list[tuple[str, str]]:
    """A (min, max) parameter: exactly two values, min <= max, both within [low, high] (above
    `low` when `above_low`)."""
    if len(values) != 2:
        return [(key, f"expected 2 values (min, max), got {len(values)}: {list(values)}")]
    if values[0] > values[1]:
        return [(key, f"min {values[0]} is greater than max {values[1]}")]
    if values[0] < low or values[1] > high or (above_low and values[0] == low):
        return [(key, f"{list(values)} is outside [{low:.4g}, {high:.4g}]: {why}")]
    return []


def _moving_trials(params) -> int:
    """How many trials move their target (at least one when the fraction is above zero)."""
    if params.moving_fraction <= 0:
        return 0
    return min(params.trials, max(1, int(round(params.moving_fraction * params.trials))))


def _measure_true_errors(world, point_m) -> tuple[float, float]:
    """Mean over both eyes of the true target's image distance from the centre (px) and of its
    angle off the optical axis (deg); capped at the image diagonal / 90 deg when behind.

    True pose and true intrinsics: the robot's own (possibly erred) model plays no part, so
    these pixel errors measure where the target really lands in the images."""
    px, deg = [], []
    for eye in ("left", "right"):
        intr = world.truth.camera_intrinsics(eye)
        pose = world.truth.eye_pose(eye)
        uv, depth = project(point_m, pose, intr)
        diagonal = math.hypot(intr.width_px, intr.height_px)
        px.append(min(float(np.linalg.norm(uv[0] - intr.centre_px)), diagonal)
                  if depth[0] > 0 else diagonal)
        d = np.asarray(point_m) - pose[:3, 3]
        cosang = float(d @ pose[:3, 2]) / float(np.linalg.norm(d))
        deg.append(math.degrees(math.acos(max(-1.0, min(1.0, cosang)))))
    return float(np.mean(px)), float(np.mean(deg))


def _measure_true_depth_error_cm(world, point_m) -> float:
    """Distance (cm) from the target of the point the TRUE eyes fixate (nearest point of their
    image-centre rays, true poses and intrinsics): whether the eyes really verge on it."""
    rays = []
    for eye in ("left", "right"):
        intr = world.truth.camera_intrinsics(eye)
        rays += list(pixel_ray(intr.centre_px, world.truth.eye_pose(eye), intr))
    fixation = closest_point_of_rays(*rays)
    return 100.0 * float(np.linalg.norm(fixation.point_m - np.asarray(point_m, float)))


class VergenceStage(Stage):
    name = "vergence"
    topics = TOPICS
    Params = VergenceParams
    requires = ()
    provides = ()
    robot_needs = {"groups": ("head", "eyes"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye")}
    default_gate = {"fixation_error_px": {"max": 1.0}, "pursuit_error_px": {"max": 3.0}}
    summary = "fixate and pursue a coloured target with eyes (version, vergence) and neck"
    retry_keeps_learning = False  # a retry re-measures: nothing is learned between attempts

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = held_target_problems(scene, params.target)
        half_turn = math.pi / 2
        for key, low, high, why in (
                ("distance_range_m", 0.0, math.inf, "a distance must be above 0"),
                ("azimuth_range_rad", -half_turn, half_turn,
                 "beyond +-pi/2 the target is behind the eyes"),
                ("elevation_range_rad", -half_turn, half_turn,
                 "beyond +-pi/2 the target is behind the eyes")):
            problems += _range_problems(key, getattr(params, key), low, high, why,
                                        above_low=key == "distance_range_m")
        if "arm" in robot.groups:
            n_arm = len(robot.groups["arm"].joints)
            if len(params.arm_rest_rad) != n_arm:
                problems.append(("arm_rest_rad", f"expected {n_arm} values (one per joint of "
                                 f"the arm: {', '.join(robot.groups['arm'].joints)}), got "
                                 f"{len(params.arm_rest_rad)}"))
        if _moving_trials(params) == 0:
            problems.append(("moving_fraction", f"{params.moving_fraction} of {params.trials} "
                             "trials moves no target, so pursuit_error_px cannot be measured "
                             "(and fails its gate); use a fraction > 0"))
        return problems

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("fixation_error_px", "fixation_error_deg", "settle_steps", "pursuit_error_px",
                "pursuit_max_error_px", "depth_error_cm", "true_depth_error_cm", "gaze_shift_deg",
                "eye_eccentricity_deg", "fixated_rate", "search_rate", "trials",
                "images_rendered")

    @classmethod
    def metric_help(cls):
        return {
            "fixation_error_px": "true target's image distance from the centre after settling, "
                                 "mean over trials and eyes",
            "fixation_error_deg": "the same as an angle off the optical axis",
            "settle_steps": "median control steps until the true error stays under tolerance",
            "pursuit_error_px": "mean true image error while the target moves",
            "pursuit_max_error_px": "largest true image error while a target moves",
            "depth_error_cm": "distance of the robot's own fixation point (its head model and "
                              "filtered joints) from the true target: carries scene.model_error "
                              "(stereo over a 68 mm baseline turns mm into cm)",
            "true_depth_error_cm": "distance of the true eyes' fixation point from the target: "
                                   "whether the eyes really verge on it (model-independent)",
            "gaze_shift_deg": "at a trial's start, how far the eyes would have to turn from rest",
            "eye_eccentricity_deg": "after fixating, how far the eyes are turned from their rest "
                                    "in the head (the neck has re-centred them from the shift)",
            "fixated_rate": "fraction of trials where the robot reported a stable fixation",
            "search_rate": "fraction of trials that needed a search",
        }

    def __init__(self, params: VergenceParams, ctx) -> None:
        super().__init__(params, ctx)
        self.fixator: Fixator | None = None

    # ---- set-up ---------------------------------------------------------------------------------
    def _prepare(self, ctx) -> Fixator:
        world, p = ctx.world, self.params
        names = world.experimenter.object_names()
        if p.target not in names:
            raise ValueError(f"vergence: the scene has no object {p.target!r} (objects: "
                             f"{list(names)}); add a kinematic sphere to scene.objects")
        spec = world.experimenter.object_spec(p.target)
        from devstages.palette import COLOURS
        for other in names:  # the experimenter clears same-coloured distractors
            if other != p.target and world.experimenter.object_spec(other).colour == spec.colour:
                world.experimenter.hide(other)
        if "arm" in world.groups:  # length checked by check_params
            world.set_joints("arm", np.array(p.arm_rest_rad))
        self._radius_m = spec.size_m / 2.0
        return Fixator(world, COLOURS[spec.colour], p.control_period_s,
                       GazeGains(neck_gain=p.neck_gain))

    def _random_target(self, rng, fixator: Fixator, table_top_z: float | None) -> np.ndarray:
        p = self.params
        head = fixator.head
        left, right = head.eye_poses(head.neck_rest_rad, head.eyes_rest_rad)
        origin = 0.5 * (left[:3, 3] + right[:3, 3])
        floor = (table_top_z if table_top_z is not None else 0.0) + p.table_clearance_m + \
            self._radius_m
        for _ in range(1000):
            d = rng.uniform(*p.distance_range_m)
            az = rng.uniform(*p.azimuth_range_rad)
            el = rng.uniform(*p.elevation_range_rad)
            point = origin + d * np.array([math.cos(el) * math.cos(az),
                                           math.cos(el) * math.sin(az), math.sin(el)])
            if point[2] >= floor + p.pursuit_radius_m and point[0] > 0.12:
                return point
        raise ValueError(
            "vergence: no target position satisfies the ranges: 1000 draws from "
            f"distance_range_m {list(p.distance_range_m)}, azimuth_range_rad "
            f"{list(p.azimuth_range_rad)}, elevation_range_rad {list(p.elevation_range_rad)} "
            f"(from the eyes' midpoint at z {origin[2]:.3f} m) never put the target's centre "
            f"at least {floor + p.pursuit_radius_m:.3f} m high (table top + table_clearance_m + "
            "radius + pursuit_radius_m) and more than 0.12 m in front of the robot; widen the "
            "ranges or raise the elevation")

    # ---- one attempt --------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p, world, rng = self.params, ctx.world, ctx.rng
        if self.fixator is None:
            self.fixator = self._prepare(ctx)
        fx = self.fixator
        images_before = fx.images_rendered
        table_z = world.experimenter.table_top_z_m()
        moving = np.zeros(p.trials, dtype=bool)
        n_moving = _moving_trials(p)
        if n_moving > 0:
            moving[rng.choice(p.trials, size=n_moving, replace=False)] = True
        fix_px, fix_deg, settle, depth, true_depth, fixated, searched, ecc, shift = (
            [] for _ in range(9))
        pursuit, pursuit_max = [], []
        for trial in range(p.trials):
            target = self._random_target(rng, fx, table_z)
            world.experimenter.place(p.target, target)
            result = self._fixate(ctx, fx, target, trial)
            fix_px.append(result["fixation_error_px"])
            fix_deg.append(result["fixation_error_deg"])
            settle.append(result["settle_steps"])
            depth.append(result["depth_error_cm"])
            true_depth.append(result["true_depth_error_cm"])
            ecc.append(result["eye_eccentricity_deg"])
            shift.append(result["gaze_shift_deg"])
            fixated.append(result["fixated"])
            searched.append(result["searched"])
            if moving[trial]:
                errors = self._pursue(ctx, fx, target, rng, trial)
                result["pursuit_error_px"] = float(np.mean(errors))
                pursuit.append(result["pursuit_error_px"])
                pursuit_max.append(float(np.max(errors)))
            ctx.log("trial", {"trial": trial, "attempt": attempt, "target_m": target.tolist(),
                              "moving": bool(moving[trial]), **result})
            ctx.progress(trial + 1, p.trials, fixation_error_px=float(np.mean(fix_px)),
                         pursuit_error_px=float(np.mean(pursuit)) if pursuit else float("nan"))
        plot_fixation(ctx, fix_px, settle, pursuit, self.params.settle_tolerance_px)
        return {
            "fixation_error_px": float(np.mean(fix_px)),
            "fixation_error_deg": float(np.mean(fix_deg)),
            "settle_steps": float(np.median(settle)),
            "pursuit_error_px": float(np.mean(pursuit)) if pursuit else float("nan"),
            "pursuit_max_error_px": float(np.max(pursuit_max)) if pursuit else float("nan"),
            "depth_error_cm": float(np.mean(depth)),
            "true_depth_error_cm": float(np.mean(true_depth)),
            "gaze_shift_deg": float(np.mean(shift)),
            "eye_eccentricity_deg": float(np.mean(ecc)),
            "fixated_rate": float(np.mean(fixated)),
            "search_rate": float(np.mean(searched)),
            "trials": float(p.trials),
            "images_rendered": float(fx.images_rendered - images_before),
        }

    def _fixate(self, ctx, fx: Fixator, target: np.ndarray, trial: int) -> dict:
        """Control until the robot's own centroids stay within tolerance for `hold_steps`."""
        p, world = self.params, ctx.world
        fx.reset()
        shift_deg = math.degrees(fx.head.eye_eccentricity_rad(target, fx.head_joints()[0]))
        true_px, true_deg, ok_run, searched = [], [], 0, False
        for step in range(p.max_settle_steps):
            err_px, err_deg = _measure_true_errors(world, target)  # what the next images show
            obs = fx.step()
            true_px.append(err_px)
            true_deg.append(err_deg)
            searched |= obs.command.mode == "search"
            ok_run = ok_run + 1 if obs.detected_error_px(fx.head) <= p.settle_tolerance_px else 0
            ctx.log_images("eyes", obs.images)
            ctx.log("gaze", {"trial": trial, "phase": "fixate", "step": step,
                             "true_error_px": err_px, **obs.message()})
            if ok_run >= p.hold_steps:
                break
        tail = max(1, min(p.hold_steps, len(true_px)))
        above = [i for i, e in enumerate(true_px) if e >= p.settle_tolerance_px]
        settle_steps = (above[-1] + 1) if above else 0
        if above and above[-1] == len(true_px) - 1:
            settle_steps = p.max_settle_steps + 1  # never settled
        fixation = fx.fixation_point()
        depth_cm = 100.0 * float(np.linalg.norm(fixation.point_m - target))
        true_depth_cm = _measure_true_depth_error_cm(world, target)
        ecc_deg = math.degrees(fx.head.eye_eccentricity_rad(fixation.point_m,
                                                            fx.head_joints()[0]))
        return {"fixation_error_px": float(np.mean(true_px[-tail:])),
                "fixation_error_deg": float(np.mean(true_deg[-tail:])),
                "settle_steps": float(settle_steps), "depth_error_cm": depth_cm,
                "true_depth_error_cm": true_depth_cm,
                "gaze_shift_deg": shift_deg, "eye_eccentricity_deg": ecc_deg,
                "fixated": bool(ok_run >= p.hold_steps), "searched": bool(searched),
                "steps": len(true_px)}

    def _pursue(self, ctx, fx: Fixator, start: np.ndarray, rng, trial: int) -> list[float]:
        """Move the target on a circle through `start` (partly in depth) and track it."""
        p, world = self.params, ctx.world
        sight = start - 0.5 * sum(pose[:3, 3] for pose in fx.head.eye_poses(*fx.head_joints()))
        sight /= np.linalg.norm(sight)
        across = np.cross([0.0, 0.0, 1.0], sight)
        across /= np.linalg.norm(across)
        up = np.cross(sight, across)
        tilt = rng.uniform(0.0, math.pi / 4)  # some of the motion is in depth: vergence pursuit
        second = math.cos(tilt) * up + math.sin(tilt) * sight
        phase0 = rng.uniform(0.0, 2.0 * math.pi)
        direction = 1.0 if rng.random() < 0.5 else -1.0
        radius = p.pursuit_radius_m
        centre = start - radius * (math.cos(phase0) * across + math.sin(phase0) * second)
        omega = direction * p.pursuit_speed_m_s / radius
        dt = fx.steps_per_control * world.dt_s
        errors = []
        for step in range(p.pursuit_steps):
            a = phase0 + omega * dt * (step + 1)
            point = centre + radius * (math.cos(a) * across + math.sin(a) * second)
            world.experimenter.place(p.target, point)
            err_px, _ = _measure_true_errors(world, point)
            obs = fx.step()
            errors.append(err_px)
            ctx.log_images("eyes", obs.images)
            ctx.log("gaze", {"trial": trial, "phase": "pursuit", "step": step,
                             "true_error_px": err_px, "target_true_m": point.tolist(),
                             **obs.message()})
        return errors
