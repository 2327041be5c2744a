"""Stage `arm_head_map`: motor (or goal) babbling with the hand foveated, into the bidirectional
arm-head map (seed section 4.1).

Each babbling sample: the arm moves to a posture on its 3-D synergy manifold (redundancy: see
`devstages.learning.arm_head_map`), the head is pre-pointed where the current map expects the
hand, the robot finds its magenta hand marker in both images and foveates it with the vergence
controller, and the pair (fixation coordinates from the head joints, arm posture) is added to
the map. Evaluation uses held-out arm postures and held-out targets fixated by the robot;
ground truth only scores. A retry continues babbling from every sample so far.

Logged (topics under /<label>/): `eyes/left`, `eyes/right` (images at log.image_hz); `gaze` (every
foveation step: centroids, neck and eye angles); `sample` (each babbling movement: synergy z, arm
angles, found, fixation coordinates and point, neck and eye angles); `learning_curve`;
`reach_test` and `look_test` (per held-out case). The map (.npz) is attached when the stage passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import GazeGains, solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, Fixator
from devstages.config.errors import did_you_mean
from devstages.core.stage import Stage, param
from devstages.stages.scene_checks import held_target_problems
from devstages.learning.arm_head_map import (ArmHeadMap, ArmSynergy, FixationFrame, goal_babble,
                                             motor_babble)
from devstages.perception.camera import project


@dataclass(frozen=True)
class ArmHeadMapParams:
    babbling: str = param("motor", choices=("motor", "goal"),
                          help="random motor babbling, or goal babbling with the current map")
    samples: int = param(300, min=1, help="babbling samples per attempt (a retry adds more)")
    compare_babbling: bool = param(False, help="also babble a second map in the other mode, "
                                               "for the learning-curve comparison (doubles "
                                               "the babbling time; the product is unaffected)")
    curve_samples: tuple[float, ...] = param(
        (10, 25, 50, 100, 150, 200, 300, 400, 600, 800), unit="samples",
        help="sample counts at which the learning curve is evaluated")
    test_targets: int = param(25, min=1, help="held-out targets for reach_error_cm")
    test_postures: int = param(25, min=1, help="held-out arm postures for look_error_px")
    target: str = param("target", help="scene object the experimenter shows as a reach target")
    synergy_joints: tuple[str, ...] = param(
        ("shoulder_flexion", "shoulder_rotation", "elbow"),
        help="the three arm joints babbling drives (the others follow or stay fixed)")
    synergy_lower_rad: tuple[float, ...] = param((0.62, -0.6, 1.1), unit="rad",
                                                 help="lower end of each babbled joint's range")
    synergy_upper_rad: tuple[float, ...] = param((1.25, 0.3, 1.9), unit="rad",
                                                 help="upper end of each babbled joint's range")
    fixed_posture_rad: tuple[float, ...] = param(
        (0.0, 0.1, 0.0, 0.0, 0.0, 0.0), unit="rad",
        help="arm posture of the joints babbling does not drive")
    wrist_joint: str = param("wrist_flexion",
                             help="joint that keeps the palm pitch constant (the marker faces "
                                  "the eyes); empty: fixed")
    pitch_joints: tuple[str, ...] = param(("shoulder_flexion", "elbow"),
                                          help="joints about the same axis as the wrist joint")
    palm_pitch_rad: float = param(1.9, unit="rad",
                                  help="sum of pitch joints + wrist joint held by the synergy")
    neighbours: int = param(12, min=2, help="k of the locally weighted regression")
    goal_exploration: float = param(0.15, min=0.0, max=1.0,
                                    help="std of the exploration noise of goal babbling "
                                         "(synergy units, range [-1, 1])")
    goal_bootstrap: int = param(20, min=1, help="motor-babbling samples before goal babbling")
    control_period_s: float = param(0.04, min=0.005, max=0.5, unit="s",
                                    help="time between two eye images / gaze commands")
    neck_gain: float = param(0.3, min=0.0, max=1.0,
                             help="fraction of the neck's pointing error removed per step")
    fixation_tolerance_px: float = param(0.5, min=0.0, unit="px",
                                         help="centroid error that ends a foveation")
    max_fixation_steps: int = param(40, min=2, help="control steps to find and foveate")
    move_timeout_s: float = param(3.0, min=0.1, unit="s", help="time allowed for a movement")
    arm_rest_rad: tuple[float, ...] = param(
        (0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
        help="arm posture while a reach target is shown (out of the way)")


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
    Params = ArmHeadMapParams
    requires = ()
    provides = ("arm_head_map",)
    # reach_error_cm averages over the held-out targets the robot found: the found rates are
    # gated too, so a map is not judged on a handful of targets (or of babbled hands)
    default_gate = {"reach_error_cm": {"max": 2.5}, "look_error_px": {"max": 4.0},
                    "target_found_rate": {"min": 0.9}, "hand_found_rate": {"min": 0.9}}
    summary = "babble the arm, foveate the hand, learn the bidirectional arm-head map"
    retry_keeps_learning = True  # a retry babbles more samples on top of every earlier one

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = held_target_problems(scene, params.target)
        if "arm" not in robot.groups:
            return problems + [("synergy_joints", f"robot '{robot.name}' has no joint group "
                                f"'arm' (groups: {', '.join(sorted(robot.groups))})")]
        arm = robot.groups["arm"].joints
        joints = ", ".join(arm)
        for key in ("synergy_joints", "pitch_joints"):
            for name in getattr(params, key):
                if name not in arm:
                    problems.append((key, f"the arm has no joint '{name}'"
                                     + did_you_mean(name, arm)))
        if params.wrist_joint and params.wrist_joint not in arm:
            problems.append(("wrist_joint", f"the arm has no joint '{params.wrist_joint}'"
                             + did_you_mean(params.wrist_joint, arm)
                             + " (or empty: no palm-pitch joint)"))
        if len(params.synergy_joints) != 3 or len(set(params.synergy_joints)) != 3:
            problems.append(("synergy_joints", "expected 3 different arm joints (the synergy is "
                             f"3-D), got {list(params.synergy_joints)}"))
        for key in ("synergy_lower_rad", "synergy_upper_rad"):
            values = getattr(params, key)
            if len(values) != len(params.synergy_joints):
                problems.append((key, f"expected {len(params.synergy_joints)} values (one per "
                                 f"synergy_joints entry), got {len(values)}: {list(values)}"))
        if len(params.synergy_lower_rad) == len(params.synergy_upper_rad):
            for name, lo, hi in zip(params.synergy_joints, params.synergy_lower_rad,
                                    params.synergy_upper_rad):
                if lo > hi:
                    problems.append(("synergy_lower_rad", f"{name}: lower {lo} is greater "
                                     f"than upper {hi} (synergy_upper_rad)"))
        for key in ("fixed_posture_rad", "arm_rest_rad"):
            values = getattr(params, key)
            if len(values) != len(arm):
                problems.append((key, f"expected {len(arm)} values (one per arm joint: "
                                 f"{joints}), got {len(values)}"))
        if any(n < 1 for n in params.curve_samples):
            problems.append(("curve_samples", "sample counts must be >= 1, got "
                             f"{list(params.curve_samples)}"))
        return problems

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("reach_error_cm", "look_error_px", "hand_in_image_rate", "samples",
                "hand_found_rate", "target_found_rate", "images_per_sample", "images_rendered",
                "reach_error_constant_cm")

    @classmethod
    def metric_help(cls):
        return {
            "reach_error_cm": "head -> arm on held-out fixated targets: hand marker to target",
            "look_error_px": "arm -> head on held-out postures: hand marker to image centres",
            "hand_in_image_rate": "fraction of look tests with the hand inside both images",
            "samples": "babbling pairs in the map",
            "hand_found_rate": "fraction of babbling movements after which the hand was foveated",
            "target_found_rate": "fraction of held-out reach targets the robot found and "
                                 "fixated (reach_error_cm averages over these)",
            "images_per_sample": "stereo pairs rendered per babbling sample",
            "images_rendered": "stereo pairs rendered in this attempt (babbling and tests)",
            "reach_error_constant_cm": "reach error of a constant (mean posture) predictor",
        }

    def __init__(self, params: ArmHeadMapParams, ctx) -> None:
        super().__init__(params, ctx)
        self.map: ArmHeadMap | None = None
        self.learners: list[_Learner] = []

    # ---- set-up ---------------------------------------------------------------------------------
    def _synergy(self, world) -> ArmSynergy:
        p = self.params
        group = world.groups["arm"]
        names = tuple(group.joint_names)
        if len(p.fixed_posture_rad) != len(names):
            raise ValueError(f"arm_head_map: fixed_posture_rad needs {len(names)} values")
        if not (len(p.synergy_joints) == len(p.synergy_lower_rad) == len(p.synergy_upper_rad)
                == 3):
            raise ValueError("arm_head_map: the synergy needs exactly three joints and ranges")
        lower = np.array(p.synergy_lower_rad)
        upper = np.array(p.synergy_upper_rad)
        centre = np.array(p.fixed_posture_rad, dtype=float)
        matrix = np.zeros((len(names), 3))
        for k, joint in enumerate(p.synergy_joints):
            i = names.index(joint)
            centre[i] = 0.5 * (lower[k] + upper[k])
            matrix[i, k] = 0.5 * (upper[k] - lower[k])
        if p.wrist_joint:
            w = names.index(p.wrist_joint)
            centre[w] = p.palm_pitch_rad - sum(centre[names.index(j)] for j in p.pitch_joints)
            matrix[w] = -sum(matrix[names.index(j)] for j in p.pitch_joints)
        return ArmSynergy(names, centre, matrix, np.asarray(group.lower_rad, float),
                          np.asarray(group.upper_rad, float))

    def _setup(self, ctx) -> None:
        p, world = self.params, ctx.world
        # own streams, drawn in a fixed order: the test set does not depend on compare_babbling
        test_seed, compare_seed = (int(v) for v in ctx.rng.integers(2 ** 32, size=2))
        from devstages.sim.scene_config import COLOURS, HAND_MARKER_COLOUR  # palette only
        self.fixator = Fixator(world, COLOURS[HAND_MARKER_COLOUR], p.control_period_s,
                               GazeGains(neck_gain=p.neck_gain))
        head = self.fixator.head
        left, right = head.eye_poses(head.neck_rest_rad, head.eyes_rest_rad)
        origin = 0.5 * (left[:3, 3] + right[:3, 3])
        frame = FixationFrame(tuple(float(v) for v in origin),
                              float(np.linalg.norm(left[:3, 3] - right[:3, 3])))
        self.synergy = self._synergy(world)
        self.map = ArmHeadMap(self.synergy, frame, k=p.neighbours)
        self.learners = [_Learner(p.babbling, self.map)]
        if p.compare_babbling:
            other = "goal" if p.babbling == "motor" else "motor"
            self.learners.append(_Learner(other, ArmHeadMap(self.synergy, frame, k=p.neighbours),
                                          np.random.default_rng(compare_seed)))
        self.marker_chain = world.chain("hand_marker")
        names = world.experimenter.object_names()
        if p.target not in names:
            raise ValueError(f"arm_head_map: the scene has no object {p.target!r} (objects: "
                             f"{list(names)}); add a kinematic sphere for reach tests")
        self.target_colour = COLOURS[world.experimenter.object_spec(p.target).colour]
        for other in names:  # only the reach target is shown, when it is shown
            world.experimenter.hide(other)
        self._make_tests(ctx, np.random.default_rng(test_seed))

    def _make_tests(self, ctx, rng: np.random.Generator) -> None:
        """Held-out test cases from their own random stream (the same for every attempt), fixated
        once by the robot."""
        p, world = self.params, ctx.world
        z_targets = rng.uniform(-1.0, 1.0, (p.test_targets, 3))
        # the experimenter puts each target where the hand can be (its own knowledge of the arm)
        self.test_points = np.array([self.marker_chain.position(self.synergy.posture(z))
                                     for z in z_targets])
        self.test_looks = self.synergy.posture(rng.uniform(-1.0, 1.0, (p.test_postures, 3)))
        self._move_arm(world, np.array(p.arm_rest_rad))
        target_fixator = Fixator(world, self.target_colour, p.control_period_s,
                                 GazeGains(neck_gain=p.neck_gain))
        self.test_heads = np.full((p.test_targets, 3), np.nan)
        for i, point in enumerate(self.test_points):
            world.experimenter.place(p.target, point)
            if self._foveate(ctx, target_fixator, f"test_target {i}", budget=3):
                self.test_heads[i] = self.map.frame.coords(target_fixator.fixation_point().point_m)
            world.experimenter.hide(p.target)
        self.test_images = target_fixator.images_rendered

    # ---- movements ----------------------------------------------------------------------------
    def _move(self, world, group: str, target: np.ndarray, tol_rad: float = 0.005) -> bool:
        """Command a posture and run the world until the joints read it (or time runs out)."""
        limits = world.groups[group]
        target = np.clip(np.asarray(target, float), limits.lower_rad, limits.upper_rad)
        world.command_joints(group, target)
        chunk = max(1, int(round(0.02 / world.dt_s)))
        for _ in range(int(math.ceil(self.params.move_timeout_s / (chunk * world.dt_s)))):
            world.step(chunk)
            if np.max(np.abs(world.read_joints(group) - target)) < tol_rad:
                return True
        return False

    def _move_arm(self, world, q: np.ndarray) -> bool:
        return self._move(world, "arm", q, tol_rad=0.01)

    def _point_head(self, world, point_m: np.ndarray) -> None:
        """Move neck and eyes to the posture that fixates a point (the map's arm -> head use)."""
        head = self.fixator.head
        neck = solve_neck(head, point_m, world.read_joints(NECK), iterations=6)
        eyes = solve_eyes(head, point_m, neck, world.read_joints(EYES), iterations=6)
        world.command_joints(NECK, neck)
        world.command_joints(EYES, eyes)
        self._move(world, NECK, neck)
        self._move(world, EYES, eyes)

    def _foveate(self, ctx, fixator: Fixator, what: str, budget: int = 1) -> bool:
        p = self.params
        fixator.reset()
        for step in range(budget * p.max_fixation_steps):
            obs = fixator.step()
            ctx.log_images("eyes", obs.images)
            ctx.log("gaze", {"what": what, "step": step, **obs.message()})
            if obs.detected_error_px(fixator.head) <= p.fixation_tolerance_px:
                return True
        return False

    # ---- babbling -----------------------------------------------------------------------------
    def _babble_one(self, ctx, learner: _Learner) -> None:
        p, world, m = self.params, ctx.world, learner.map
        rng = learner.rng if learner.rng is not None else ctx.rng
        if learner.mode == "goal":
            z = goal_babble(m, rng, exploration=p.goal_exploration, bootstrap=p.goal_bootstrap)
        else:
            z = motor_babble(rng)
        q = self.synergy.posture(z)
        arrived = self._move_arm(world, q)
        if m.samples >= 10:
            self._point_head(world, m.point_for_arm(q))
        before = self.fixator.images_rendered
        index = learner.tried
        found = arrived and self._foveate(ctx, self.fixator, f"{learner.mode} sample {index}")
        learner.images += self.fixator.images_rendered - before
        learner.tried += 1
        record = {"babbling": learner.mode, "index": index, "z": z.tolist(),
                  "arm_rad": world.read_joints("arm").tolist(), "arrived": bool(arrived),
                  "found": bool(found)}
        if found:
            learner.found += 1
            fixation = self.fixator.fixation_point()
            h = m.frame.coords(fixation.point_m)
            m.add(h[None], q[None])
            record.update(head_coords=h.tolist(), fixation_point_m=fixation.point_m.tolist(),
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
        learner.curve.append((learner.map.samples, self._curve_error_cm(learner.map)))
        ctx.log("learning_curve", {"babbling": learner.mode, "samples": learner.curve[-1][0],
                                   "reach_error_cm": learner.curve[-1][1]})

    def _curve_error_cm(self, arm_head_map: ArmHeadMap) -> float:
        """Reach error on the held-out targets by the arm's kinematics (a metric, no motion)."""
        if arm_head_map.samples == 0:
            return float("nan")  # an empty map predicts nothing
        errors = []
        for h, point in zip(self.test_heads, self.test_points):
            if not np.all(np.isfinite(h)):
                continue
            q = arm_head_map.arm_for_head(h)
            errors.append(np.linalg.norm(self.marker_chain.position(q) - point))
        return 100.0 * float(np.mean(errors)) if errors else float("nan")

    # ---- evaluation in the world ----------------------------------------------------------------
    def _reach_tests(self, ctx) -> tuple[float, float]:
        world = ctx.world
        errors, constant = [], []
        q_mean = self.synergy.posture(self.map.arm_latents.mean(axis=0))
        p_mean = self.marker_chain.position(q_mean)
        for i, (h, point) in enumerate(zip(self.test_heads, self.test_points)):
            if not np.all(np.isfinite(h)):
                errors.append(float("nan"))
                continue
            q = self.map.arm_for_head(h)
            self._move_arm(world, q)
            err = float(np.linalg.norm(world.truth.hand_marker_position() - point))
            errors.append(err)
            constant.append(float(np.linalg.norm(p_mean - point)))
            ctx.log("reach_test", {"test": i, "head_coords": h.tolist(), "arm_rad": q.tolist(),
                                   "target_m": point.tolist(), "error_cm": 100.0 * err})
        found = [e for e in errors if np.isfinite(e)]
        if not found:
            return float("nan"), float("nan")
        return 100.0 * float(np.mean(found)), 100.0 * float(np.mean(constant))

    def _look_tests(self, ctx) -> tuple[float, float]:
        world = ctx.world
        errors, inside = [], []
        for i, q in enumerate(self.test_looks):
            self._move_arm(world, q)
            self._point_head(world, self.map.point_for_arm(q))
            marker = world.truth.hand_marker_position()
            eye_err, eye_in = [], []
            for eye in ("left", "right"):
                intr = world.camera_intrinsics(eye)
                uv, depth = project(marker, world.truth.eye_pose(eye), intr)
                diagonal = math.hypot(intr.width_px, intr.height_px)
                eye_err.append(min(float(np.linalg.norm(uv[0] - intr.centre_px)), diagonal)
                               if depth[0] > 0 else diagonal)
                eye_in.append(world.truth.project(eye, marker) is not None)
            errors.append(float(np.mean(eye_err)))
            inside.append(all(eye_in))
            ctx.log("look_test", {"test": i, "arm_rad": q.tolist(), "error_px": errors[-1],
                                  "in_image": inside[-1]})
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
            reach_cm, constant_cm = self._reach_tests(ctx)
            look_px, in_image = self._look_tests(ctx)
        else:  # babbling found no hand: the map predicts nothing, so nothing can be measured
            ctx.log("reach_test", {"skipped": "the map has no samples"})
            reach_cm = constant_cm = look_px = in_image = float("nan")
        ctx.provide("arm_head_map", self.map)
        self._plot(ctx)
        main = self.learners[0]
        return {
            "reach_error_cm": reach_cm,
            "look_error_px": look_px,
            "hand_in_image_rate": in_image,
            "samples": float(self.map.samples),
            "hand_found_rate": main.found / max(main.tried, 1),
            "target_found_rate": float(np.mean(np.all(np.isfinite(self.test_heads), axis=1))),
            "images_per_sample": main.images / max(main.tried, 1),
            "images_rendered": float(test_images + self.fixator.images_rendered - babble_before),
            "reach_error_constant_cm": constant_cm,
        }

    def _plot(self, ctx) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker

        ctx.plots_dir.mkdir(parents=True, exist_ok=True)
        rows = ["babbling,samples,reach_error_cm"] + [
            f"{lr.mode},{n},{e:.4f}" for lr in self.learners for n, e in lr.curve]
        (ctx.plots_dir / f"{ctx.label}_learning_curve.csv").write_text("\n".join(rows) + "\n")
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for learner in self.learners:
            curve = [(n, e) for n, e in learner.curve if n > 0]  # log axis: no empty map
            if curve:
                counts, errs = zip(*curve)
                ax.plot(counts, errs, "o-", label=f"{learner.mode} babbling")
        ax.axhline(2.5, color="k", ls="--", lw=0.8, label="default gate")
        ax.set_xscale("log")
        ticks = sorted({n for lr in self.learners for n, _ in lr.curve if n > 0})
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%d"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("babbling samples")
        ax.set_ylabel("reach error (cm, held-out targets)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(ctx.plots_dir / f"{ctx.label}_learning_curve.png", dpi=90)
        plt.close(fig)

        points = self.map.frame.point(self.map.head_coords)
        fig, axes = plt.subplots(1, 2, figsize=(9, 4))
        for ax, (i, j, a, b) in zip(axes, ((0, 1, "x (m)", "y (m)"), (0, 2, "x (m)", "z (m)"))):
            ax.scatter(points[:, i], points[:, j], c=np.arange(len(points)), s=6, cmap="viridis",
                       label="babbled hand (fixation point)")
            ax.scatter(self.test_points[:, i], self.test_points[:, j], marker="x", c="r", s=20,
                       label="held-out targets")
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            ax.set_aspect("equal", adjustable="datalim")
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{ctx.label}: {len(points)} babbled hand positions (colour: order)")
        fig.tight_layout()
        fig.savefig(ctx.plots_dir / f"{ctx.label}_workspace.png", dpi=90)
        plt.close(fig)
