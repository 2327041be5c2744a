"""Stage `arm_head_map`: motor (or goal) babbling with the hand foveated, into the bidirectional
arm-head map (D5.2 section 4.1).

Each babbling sample: the arm moves to a posture on its 3-D synergy (palm held level over the
table top, see `params`), the head is pre-pointed where the current map expects the
hand, the robot finds its magenta hand marker in both images and foveates it, and the pair
(fixation coordinates of the hand, synergy coordinates) is added to the map.

Sensing under noise (`sensing`): a found hand is measured with the head held still
(encoder reads and centroids averaged as needed, rays triangulated); movements arrive when
settled. The regression down-weights samples that disagree with their neighbours.

Evaluation (`trials`): reach targets drawn in space, independently of the synergy, and
fixated by the robot; arm postures drawn on the synergy for the look test; ground truth only
scores. A retry continues babbling from every sample so far.

Logged (topics under /<label>/): `eyes/left`, `eyes/right` (images at log.image_hz); `gaze` (every
foveation step); `sample` (each babbling movement: synergy z, arm angles, found, fixation
coordinates and point, frames averaged); `learning_curve`; `reach_test` and `look_test` (per
held-out case). The map (.npz) is attached when the stage passes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import GazeGains
from devstages.control.gaze_loop import EYES, NECK, Fixator
from devstages.core.stage import Stage
from devstages.learning.arm_head_map import (ArmHeadMap, FixationFrame, goal_babble,
                                             motor_babble)
from devstages.stages.arm_head_map import trials as trials
from devstages.stages.arm_head_map.params import ArmHeadMapParams, build_synergy, param_problems
from devstages.stages.arm_head_map.plots import plot_learning_curve, plot_workspace
from devstages.stages.arm_head_map.sensing import HandSensing
from devstages.stages.arm_head_map.topics import TOPICS


@dataclass
class _Learner:
    """One babbling mode's map and its bookkeeping (a retry continues from it)."""

    mode: str
    map: ArmHeadMap
    rng: np.random.Generator | None = None  # None: the attempt's ctx.rng
    curve: list = field(default_factory=list)  # (samples, reach error cm by kinematics)
    tried: int = 0
    found: int = 0
    images: int = 0


class ArmHeadMapStage(Stage):
    name = "arm_head_map"
    topics = TOPICS
    Params = ArmHeadMapParams
    requires = ()
    provides = ("arm_head_map",)
    robot_needs = {"groups": ("head", "eyes", "arm"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand_marker")}
    retry_keeps_learning = True
    # reach_error_cm averages over the held-out targets the robot found: the found rates are
    # gated too, so a map is not judged on a handful of targets (or of babbled hands)
    default_gate = {"reach_error_cm": {"max": 2.5}, "look_error_px": {"max": 4.0},
                    "target_found_rate": {"min": 0.9}, "hand_found_rate": {"min": 0.9}}
    summary = "babble the arm, foveate the hand, learn the bidirectional arm-head map"
    retry_keeps_learning = True  # a retry babbles more samples on top of every earlier one

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        return param_problems(params, scene, robot)

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("reach_error_cm", "reach_error_image_frac", "reach_error_nn_cm",
                "reach_error_constant_cm", "reach_error_median_cm", "reach_error_p90_cm",
                "coverage_rate", "reach_error_covered_cm", "look_error_px", "hand_in_image_rate", "samples",
                "hand_found_rate", "target_found_rate", "frames_per_fixation",
                "images_per_sample", "images_rendered")

    @classmethod
    def metric_help(cls):
        return {
            "reach_error_cm": "head -> arm on held-out targets drawn in space (not on the "
                              "synergy): mean distance of the moved hand marker from the "
                              "target, over the targets the robot found",
            "reach_error_image_frac": "reach error across the line of sight as a fraction of "
                                      "the horizontal field of view (D5.2: ~5 cm = 15 %)",
            "reach_error_nn_cm": "baseline on the same targets: the babbled posture whose "
                                 "fixation was nearest (by the arm's kinematics)",
            "reach_error_constant_cm": "baseline on the same targets: the mean babbled "
                                       "posture (by the arm's kinematics)",
            "reach_error_median_cm": "median of the reach errors",
            "reach_error_p90_cm": "90th percentile of the reach errors",
            "coverage_rate": "fraction of found targets inside the map's coverage "
                             "(coverage_margin > 0)",
            "reach_error_covered_cm": "reach_error_cm over the targets inside the coverage",
            "look_error_px": "arm -> head on held-out postures: hand marker to image centres",
            "hand_in_image_rate": "fraction of look tests with the hand inside both images",
            "samples": "babbling pairs in the map",
            "hand_found_rate": "fraction of babbling movements after which the hand was foveated",
            "target_found_rate": "fraction of held-out reach targets the robot found and "
                                 "fixated (reach_error_cm averages over these)",
            "frames_per_fixation": "settled frames averaged per accepted babbling fixation",
            "images_per_sample": "stereo pairs rendered per babbling sample",
            "images_rendered": "stereo pairs rendered in this attempt (babbling and tests)",
        }

    def __init__(self, params: ArmHeadMapParams, ctx) -> None:
        super().__init__(params, ctx)
        self.map: ArmHeadMap | None = None
        self.learners: list[_Learner] = []
        self.frames_used: list[int] = []

    # ---- set-up ---------------------------------------------------------------------------------
    def _setup(self, ctx) -> None:
        p, world = self.params, ctx.world
        # own streams, drawn in a fixed order: the test set does not depend on compare_babbling
        test_seed, compare_seed = (int(v) for v in ctx.rng.integers(2 ** 32, size=2))
        from devstages.palette import COLOURS, HAND_MARKER_COLOUR
        self.fixator = Fixator(world, COLOURS[HAND_MARKER_COLOUR], p.control_period_s,
                               GazeGains(neck_gain=p.neck_gain))
        head = self.fixator.head
        left, right = head.eye_poses(head.neck_rest_rad, head.eyes_rest_rad)
        origin = 0.5 * (left[:3, 3] + right[:3, 3])
        frame = FixationFrame(tuple(float(v) for v in origin),
                              float(np.linalg.norm(left[:3, 3] - right[:3, 3])))
        self.synergy = build_synergy(p, world)
        self.sensing = HandSensing(p, frame)
        self.map = self._new_map(frame)
        self.learners = [_Learner(p.babbling, self.map)]
        if p.compare_babbling:
            other = "goal" if p.babbling == "motor" else "motor"
            self.learners.append(_Learner(other, self._new_map(frame),
                                          np.random.default_rng(compare_seed)))
        names = world.experimenter.object_names()
        if p.target not in names:
            raise ValueError(f"arm_head_map: the scene has no object {p.target!r} (objects: "
                             f"{list(names)}); add a kinematic sphere for reach tests")
        self.target_colour = COLOURS[world.experimenter.object_spec(p.target).colour]
        for other in names:  # only the reach target is shown, when it is shown
            world.experimenter.hide(other)
        self._setup_trials(ctx, np.random.default_rng(test_seed))

    def _new_map(self, frame: FixationFrame) -> ArmHeadMap:
        p = self.params
        return ArmHeadMap(self.synergy, frame, k=p.neighbours, robust=p.robust_regression)

    def _setup_trials(self, ctx, rng: np.random.Generator) -> None:
        """Held-out test cases from their own random stream (the same for every attempt): reach
        targets placed by the experimenter and fixated once by the robot; look postures."""
        p, world = self.params, ctx.world
        self.test_points, self.test_draws = trials._setup_trial_reach_targets(
            world, self.synergy, p, rng, p.test_targets)
        ctx.log("reach_targets", {"targets_m": [dict(zip("xyz", t)) for t in self.test_points.tolist()],
                                  **self.test_draws})
        self.test_looks = self.synergy.posture(rng.uniform(-1.0, 1.0, (p.test_postures, 3)))
        self.sensing.move_arm(world, np.array(p.arm_rest_rad))
        target_fixator = Fixator(world, self.target_colour, p.control_period_s,
                                 GazeGains(neck_gain=p.neck_gain))
        self.test_heads = np.full((len(self.test_points), 3), np.nan)
        for i, point in enumerate(self.test_points):
            world.experimenter.place(p.target, point)
            coords, _ = self.sensing.fixate(ctx, target_fixator, f"test_target {i}",
                                     3 * p.max_fixation_steps, p.test_fixation_frames,
                                     p.test_joint_reads)
            if coords is not None:
                self.test_heads[i] = coords
            world.experimenter.hide(p.target)
        self.test_images = target_fixator.images_rendered

    # ---- babbling -----------------------------------------------------------------------------
    def _babble_one(self, ctx, learner: _Learner) -> None:
        p, world, m = self.params, ctx.world, learner.map
        rng = learner.rng if learner.rng is not None else ctx.rng
        if learner.mode == "goal":
            z = goal_babble(m, rng, exploration=p.goal_exploration, bootstrap=p.goal_bootstrap)
        else:
            z = motor_babble(rng)
        q = self.synergy.posture(z)
        arrived = self.sensing.move_arm(world, q)
        if m.samples >= 10:
            self.sensing.point_head(world, self.fixator.head, m.point_for_arm(q))
        before = self.fixator.images_rendered
        index = learner.tried
        h, frames = (None, 0)
        if arrived:
            h, frames = self.sensing.fixate(ctx, self.fixator, f"{learner.mode} sample {index}",
                                     p.max_fixation_steps, 1, p.joint_reads,
                                     p.give_up_steps if m.samples >= 10 else None)
        learner.images += self.fixator.images_rendered - before
        learner.tried += 1
        record = {"babbling": learner.mode, "index": index, "z": z.tolist(),
                  "arm_rad": world.read_joints("arm").tolist(), "arrived": bool(arrived),
                  "found": h is not None, "frames": frames}
        if h is not None:
            learner.found += 1
            if learner is self.learners[0]:
                self.frames_used.append(frames)
            m.add(h[None], q[None], latents=z[None])
            record.update(head_coords=h.tolist(),
                          fixation_point_m=m.frame.point(h).tolist(),
                          neck_rad=world.read_joints(NECK).tolist(),
                          eyes_rad=world.read_joints(EYES).tolist())
        ctx.log("sample", record)

    def _babble(self, ctx, learner: _Learner, n_samples: int, report: bool) -> None:
        marks = sorted(int(c) for c in self.params.curve_samples)
        for k in range(n_samples):
            self._babble_one(ctx, learner)
            n = learner.map.samples
            if n in marks and (not learner.curve or learner.curve[-1][0] < n):
                self._curve_point(ctx, learner)
            if report:
                latest = {"samples": float(n)}
                if learner.curve:  # the latest learning-curve point: the gate metric's estimate
                    latest["reach_error_cm"] = learner.curve[-1][1]
                ctx.progress(k + 1, n_samples, **latest)
        if not learner.curve or learner.curve[-1][0] != learner.map.samples:
            self._curve_point(ctx, learner)

    def _curve_point(self, ctx, learner: _Learner) -> None:
        error_cm = self._score_kinematic_reach_cm(ctx.world, learner.map)
        learner.curve.append((learner.map.samples, error_cm))
        ctx.log("learning_curve", {"babbling": learner.mode, "samples": learner.map.samples,
                                   "reach_error_cm": error_cm})

    # ---- scoring (ground truth) ------------------------------------------------------------------
    def _score_marker_positions(self, world, postures: np.ndarray) -> np.ndarray:
        """Where the true arm's kinematics put the hand marker at each posture (no motion)."""
        chain = trials._measure_true_chain(world, "hand_marker")
        pick = [list(self.synergy.joint_names).index(j) for j in chain.joint_names]
        return np.array([chain.position(q[pick]) for q in np.atleast_2d(postures)])

    def _score_kinematic_reach_cm(self, world, arm_head_map: ArmHeadMap) -> float:
        """Learning-curve point: mean reach error on the found targets by the TRUE arm's
        kinematics (FK of the predicted posture: a metric, no motion)."""
        found = np.all(np.isfinite(self.test_heads), axis=1)
        if arm_head_map.samples == 0 or not found.any():
            return float("nan")  # an empty map predicts nothing
        q = arm_head_map.arm_for_head(self.test_heads[found])
        reached = self._score_marker_positions(world, q)
        return 100.0 * float(np.mean(np.linalg.norm(reached - self.test_points[found], axis=1)))

    def _score_reach(self, ctx) -> dict[str, float]:
        """Move the arm to the map's posture for each found target; measure the true marker.
        Beside it, on the same targets, the nearest-neighbour and constant baselines."""
        p, world, m = self.params, ctx.world, self.map
        found = np.flatnonzero(np.all(np.isfinite(self.test_heads), axis=1))
        nan = float("nan")
        if len(found) == 0 or m.samples == 0:
            return {k: nan for k in ("reach_error_cm", "reach_error_image_frac",
                                     "reach_error_nn_cm", "reach_error_constant_cm",
                                     "reach_error_median_cm", "reach_error_p90_cm",
                                     "coverage_rate", "reach_error_covered_cm")}
        targets, heads = self.test_points[found], self.test_heads[found]
        vectors = []
        margins = m.coverage_margin(heads)
        for i, h, point, margin in zip(found, heads, targets, margins):
            q = m.arm_for_head(h)
            self.sensing.move_arm(world, q)
            err = trials._score_hand_marker_m(world) - point
            vectors.append(err)
            ctx.log("reach_test", {"test": int(i), "head_coords": h.tolist(),
                                   "arm_rad": q.tolist(), "target_m": point.tolist(),
                                   "error_cm": 100.0 * float(np.linalg.norm(err)),
                                   "coverage_margin_m": float(margin)})
        vectors = np.array(vectors)
        errors = np.linalg.norm(vectors, axis=1)
        # baselines, by the true arm's kinematics like the learning curve
        scale = m.head_to_arm.x.std(axis=0)
        scale = np.where(scale > 1e-12, scale, 1.0)
        nearest = np.argmin(np.linalg.norm((heads[:, None, :] - m.head_to_arm.x[None]) / scale,
                                           axis=2), axis=1)
        nn_reached = self._score_marker_positions(world, m.synergy.posture(
            m.head_to_arm.y[nearest]))
        constant = self._score_marker_positions(world, m.synergy.posture(
            m.arm_latents.mean(axis=0)))[0]
        fov = trials.horizontal_fov_rad(self._score_intrinsics(world))
        frac = trials._score_image_fraction(world, vectors, targets, fov)
        return {"reach_error_cm": 100.0 * float(np.mean(errors)),
                "reach_error_image_frac": float(np.mean(frac)),
                "reach_error_nn_cm": 100.0 * float(np.mean(np.linalg.norm(
                    nn_reached - targets, axis=1))),
                "reach_error_constant_cm": 100.0 * float(np.mean(np.linalg.norm(
                    constant - targets, axis=1))),
                "reach_error_median_cm": 100.0 * float(np.median(errors)),
                "reach_error_p90_cm": 100.0 * float(np.percentile(errors, 90)),
                "coverage_rate": float(np.mean(margins > 0)),
                "reach_error_covered_cm": 100.0 * float(np.mean(errors[margins > 0]))
                if np.any(margins > 0) else nan}

    @staticmethod
    def _score_intrinsics(world):
        return world.truth.camera_intrinsics("left")

    def _score_look(self, ctx) -> tuple[float, float]:
        world = ctx.world
        errors, inside = [], []
        for i, q in enumerate(self.test_looks):
            self.sensing.move_arm(world, q)
            self.sensing.point_head(world, self.fixator.head, self.map.point_for_arm(q))
            error, seen = trials._score_look(world, trials._score_hand_marker_m(world))
            errors.append(error)
            inside.append(seen)
            ctx.log("look_test", {"test": i, "arm_rad": q.tolist(), "error_px": error,
                                  "in_image": seen})
        return float(np.mean(errors)), float(np.mean(inside))

    # ---- one attempt --------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        test_images = 0
        if self.map is None:
            self._setup(ctx)
            test_images = self.test_images
        babble_before = self.fixator.images_rendered
        for i, learner in enumerate(self.learners):
            self._babble(ctx, learner, p.samples, report=i == 0)
        if self.map.samples > 0:
            reach = self._score_reach(ctx)
            look_px, in_image = self._score_look(ctx)
        else:  # babbling found no hand: the map predicts nothing, so nothing can be measured
            ctx.log("reach_test", {"skipped": "the map has no samples"})
            reach = self._score_reach(ctx)
            look_px = in_image = float("nan")
        ctx.provide("arm_head_map", self.map)
        gate = getattr(ctx, "gate", {}).get("reach_error_cm")
        plot_learning_curve(ctx, self.learners, None if gate is None else gate.max)
        table = ctx.world.table
        plot_workspace(ctx, self.map.frame.point(self.map.head_coords), self.test_points,
                       None if table is None else table.top_z_m)
        main = self.learners[0]
        return {
            **reach,
            "look_error_px": look_px,
            "hand_in_image_rate": in_image,
            "samples": float(self.map.samples),
            "hand_found_rate": main.found / max(main.tried, 1),
            "target_found_rate": float(np.mean(np.all(np.isfinite(self.test_heads), axis=1)))
            if len(self.test_heads) else 0.0,
            "frames_per_fixation": float(np.mean(self.frames_used)) if self.frames_used
            else float("nan"),
            "images_per_sample": main.images / max(main.tried, 1),
            "images_rendered": float(test_images + self.fixator.images_rendered - babble_before),
        }
