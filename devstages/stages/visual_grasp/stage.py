"""Stage `visual_grasp`: visual control of grasp (D5.2 section 4.2, second stage of object
reaching): "The Head-Arm map is used to move the hand to the objects vicinity. Then, accurate
positioning is achieved by visual guidance in closed loop. [...] the hand closing after touch."

Each training trial, on one randomized placement:
1. the robot foveates the object (its colour) and keeps the head there;
2. two baselines, same placement, each followed by the experimenter putting the object back and
   the head returning to the posture that foveated it: the open-loop reach of stage `reach`
   aimed through the arm-head map (`open_loop_success_rate`, D5.2's comparison), and the
   open-loop reach aimed at the servo's own target, the self-calibrated stereo point, through
   the robot's own arm model (`model_open_loop_success_rate`, the strong baseline); both with
   the same reflex grasp and restarts (`baselines.py`);
3. the arm-head map brings the hand to the pre-grasp point (open loop); then uncalibrated visual
   servoing (`devstages.control.broyden`): the hand marker's pixel positions in both eyes y are
   driven to y*, the image position the marker must have when the palm centre is at the target
   (the object's stereo point, self-calibrated as in the near-space map, and the marker-to-palm
   offset of the robot's own kinematics, projected through its own eye model, plus what that
   model got wrong where the object is seen: `Perceived.image_offset_px`). The image Jacobian over the three servo joints starts
   from the `image_jacobian` memory when an earlier trial refined one nearby, else from three
   exploratory moves (or the robot's own model); Broyden refines it every step; the refined
   Jacobian is stored back. Aligned at the pre-grasp point, the target slides forward along the
   hand axis (still servoed) until the touch sensors fire;
4. reflex: close, lift, hold; success = the object stays >= 5 cm up for 1 s, held by friction;
5. restart: a grasp the hand itself felt fail (no touch at the end of the approach, jaws that
   closed on nothing, or nothing between them after the lift) is restarted, up to
   `grasp_attempts` grasps: withdraw to rest, foveate the object again where it now lies, plan
   and servo again. D5.2's infant "restart[s] the grasp quite often"; the open-loop baseline
   gets the same restarts, and the first grasps' rates are reported beside.

After training, the memory as it was after each of `learning_checkpoints` training grasps
(frozen) grasps the same `heldout_placements` once each (`learning.py`): the learning curve and
`learning_gain`.

Logged: `/<label>/servo` (every servo step: phase, y, y*, error, Jacobian condition number,
touch), `/<label>/touch`, `/<label>/attempt` (each grasp: touched, how, felt held),
`/<label>/trial`, `/<label>/heldout` (each held-out grasp), `/<label>/eyes/*` images.
"""

from __future__ import annotations

import numpy as np

from devstages.control.broyden import JacobianMemory
from devstages.core.stage import Stage
from devstages.grasping.bench import GraspBench
from devstages.grasping.servo import VisualServo
from devstages.stages.visual_grasp.baselines import open_loop_grasp
from devstages.stages.visual_grasp.learning import (FrozenMemory, evaluate_heldout,
                                                    heldout_placements, learning_metric_names,
                                                    learning_metrics)
from devstages.stages.visual_grasp.metrics import TRIAL_METRICS, trial_metrics
from devstages.stages.visual_grasp.metric_help import metric_help
from devstages.stages.visual_grasp.params import VisualGraspParams, visual_grasp_problems
from devstages.stages.visual_grasp.topics import TOPICS, loggable_trial


class VisualGraspStage(Stage):
    name = "visual_grasp"
    topics = TOPICS
    Params = VisualGraspParams
    requires = ("arm_head_map",)
    provides = ("image_jacobian",)
    robot_needs = {"groups": ("head", "eyes", "arm", "hand"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand", "hand_marker"),
                   "touch": ("palm", "fingers", "thumb")}
    default_gate = {"grasp_success_rate": {"min": 0.9},
                    "grasp_gain_over_open_loop": {"min": 0.05},
                    "grasp_gain_over_model_open_loop": {"min": 0.0},
                    "learning_gain": {"min": 0.2}}
    summary = "arm-head map to the object's vicinity, Broyden visual servoing, reflex grasp"
    retry_keeps_learning = True  # the image_jacobian memory carries over to a retry

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        marks = params.learning_checkpoints if params.heldout_placements > 0 else ()
        return (TRIAL_METRICS + learning_metric_names(marks)
                + ("jacobians_stored", "trials", "images_rendered", "physics_steps",
                   "heldout_physics_steps", "heldout_images_rendered"))

    @classmethod
    def metric_help(cls):
        return metric_help()

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        return visual_grasp_problems(params, scene, robot)

    def __init__(self, params, ctx) -> None:
        super().__init__(params, ctx)
        self.bench: GraspBench | None = None
        self.memory: JacobianMemory | None = None
        self.servo: VisualServo | None = None

    # ---- one trial --------------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        if self.bench is None:
            self.bench = GraspBench(p, ctx)
            self.memory = JacobianMemory(p.memory_radius, self.bench.family.servo_joints)
            self.servo = VisualServo(p, self.bench, self.memory)
        bench = self.bench
        bench.images = bench.physics_steps = 0
        placements = bench.placements(ctx.rng)
        marks = tuple(p.learning_checkpoints) if p.heldout_placements > 0 else ()
        snapshots = {0: FrozenMemory(self.memory)} if 0 in marks else {}
        results = []
        self.strip: list[tuple[str, np.ndarray]] = []
        for k, (name, x, y) in enumerate(placements):
            results.append(self._trial(ctx, k, name, x, y))
            if k + 1 in marks:
                snapshots[k + 1] = FrozenMemory(self.memory)
            done = [r for r in results if r["found"]]
            ctx.progress(k + 1, len(placements), grasp_success_rate=float(
                np.mean([r["lifted"] for r in done])) if done else float("nan"))
        before = (bench.physics_steps, bench.images)
        heldout = evaluate_heldout(ctx, p, bench, snapshots, heldout_placements(
            bench, ctx.rng, p.heldout_placements), len(placements)) if marks else []
        cost = {"heldout_physics_steps": float(bench.physics_steps - before[0]),
                "heldout_images_rendered": float(bench.images - before[1])}
        ctx.provide("image_jacobian", self.memory)
        from devstages.stages.visual_grasp.plots import plot_learning, plot_servo
        plot_servo(ctx, results, self.strip)
        if marks:
            plot_learning(ctx, heldout, marks)
        return {**trial_metrics(results, p), **learning_metrics(heldout, marks), **cost,
                "jacobians_stored": float(len(self.memory)), "trials": float(len(results)),
                "images_rendered": float(bench.images),
                "physics_steps": float(bench.physics_steps)}

    def _trial(self, ctx, k: int, name: str, x: float, y: float) -> dict:
        p, bench, world = self.params, self.bench, ctx.world
        start = bench._setup_trial(world, name, x, y)
        colour = world.experimenter.object_spec(name).colour
        seen = bench.perceive(ctx, colour)
        out = {"trial": k, "object": name, "found": seen is not None, "lifted": False,
               "open_loop_lifted": False, "model_open_loop_lifted": False, "servo_errors": [],
               "attempts": 0, "open_loop_attempts": 0, "model_open_loop_attempts": 0}
        frames = [] if not self.strip else None
        if seen is None:
            ctx.log("trial", loggable_trial(out))
            return out
        if frames is not None:
            frames.append(("foveated", world.render_eyes()["left"]))
        first = seen
        out["object_belief_error_m"] = self._score_belief(world, name, seen)
        for aim, key in (("map", "open_loop"), ("model", "model_open_loop")):
            if getattr(p, f"compare_{key}"):  # the same approach, as far, without vision
                out.update(self._baseline(ctx, name, first, start, aim, key))
                start = bench._setup_trial(world, name, x, y)  # the same placement again
                bench.move_head(world, first.neck_rad, first.eyes_rad)
        grasp = self.servo.grasp(ctx, k, first, p.grasp_attempts, frames)
        out.update(grasp)
        if grasp["grasp_touched"]:
            if frames is not None:
                frames.append(("lifted", world.render_eyes()["left"]))
            out.update(bench._score_hold(world, name, start))
        out["first_lifted"] = bool(out["lifted"] and out["attempts"] == 1)
        if frames is not None and out["first_lifted"]:
            self.strip = frames
        ctx.log("trial", loggable_trial(out))
        return out

    def _baseline(self, ctx, name: str, seen, start, aim: str, key: str) -> dict:
        """One open-loop baseline on this placement, scored (truth) as the servo is."""
        bench = self.bench
        ol = open_loop_grasp(ctx, bench, seen, start, aim, self.params.grasp_attempts)
        lifted = bool(ol["lifted_hand"]
                      and bench._score_hold(ctx.world, name, start)["lifted"])
        out = {f"{key}_attempts": ol["attempts"], f"{key}_lifted": lifted,
               f"{key}_first_lifted": lifted and ol["attempts"] == 1}
        if "first_reach_error_m" in ol:
            out[f"{key}_reach_error_m"] = ol["first_reach_error_m"]
        return out

    @staticmethod
    def _score_belief(world, name: str, seen) -> float:
        """The robot's 3-D point of the object (self-calibrated stereo, what the servo's targets
        are built on) against its true centre."""
        return float(np.linalg.norm(np.asarray(seen.position_m)
                                    - world.truth.object_position(name)))
