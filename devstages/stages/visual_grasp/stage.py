"""Stage `visual_grasp`: visual control of grasp (D5.2 section 4.2, second stage of object
reaching): "The Head-Arm map is used to move the hand to the objects vicinity. Then, accurate
positioning is achieved by visual guidance in closed loop. [...] the hand closing after touch."

Each trial, on one randomized placement:
1. the robot foveates the object (its colour) and keeps the head there;
2. baseline, same placement: the open-loop reach of stage `reach` with the same reflex grasp
   (`open_loop_success_rate`); the experimenter then puts the object back and the robot's head
   returns to the posture that foveated it;
3. the arm-head map brings the hand to the pre-grasp point (open loop); then uncalibrated visual
   servoing (`devstages.control.broyden`): the hand marker's pixel positions in both eyes y are
   driven to y*, the image position the marker must have when the palm centre is at the target
   (the object's stereo point, self-calibrated as in the near-space map, and the marker-to-palm
   offset of the robot's own kinematics, projected through its own eye model, plus what that model got wrong where the object is seen:
   `Perceived.image_offset_px`). The image Jacobian over the three servo joints starts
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

Logged: `/<label>/servo` (every servo step: phase, y, y*, error, Jacobian condition number,
touch), `/<label>/touch`, `/<label>/attempt` (each grasp: touched, how, felt held),
`/<label>/trial`, `/<label>/eyes/*` images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.broyden import JacobianMemory
from devstages.core.stage import Stage, param
from devstages.grasping.bench import GraspBench
from devstages.grasping.params import ServoParams, bench_problems
from devstages.grasping.servo import VisualServo
from devstages.stages.visual_grasp.topics import TOPICS, loggable_trial


@dataclass(frozen=True)
class VisualGraspParams(ServoParams):
    trials: int = param(20, min=1, max=10000,
                        help="randomized placements (each perceived by the robot)")
    compare_open_loop: bool = param(True, help="also run the open-loop grasp on each placement")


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
                    "grasp_gain_over_open_loop": {"min": 0.05}}
    summary = "arm-head map to the object's vicinity, Broyden visual servoing, reflex grasp"
    retry_keeps_learning = True  # the image_jacobian memory carries over to a retry

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("grasp_success_rate", "open_loop_success_rate", "grasp_gain_over_open_loop",
                "grasp_first_attempt_success_rate", "open_loop_first_attempt_success_rate",
                "grasp_attempts_mean", "open_loop_attempts_mean",
                "open_loop_reach_error_cm", "open_loop_reach_error_max_cm",
                "open_loop_reach_success_rate", "object_belief_error_cm", "servo_steps_median",
                "servo_steps_first_vs_last", "servo_steps_explored_median",
                "servo_steps_recalled_median", "final_alignment_px", "touch_to_close_steps",
                "aligned_rate", "found_rate", "jacobians_stored", "trials", "images_rendered",
                "physics_steps")

    @classmethod
    def metric_help(cls):
        return {
            "grasp_success_rate": "trials whose object rose >= success_rise_m and stayed up for "
                                  "hold_s (truth) after at most grasp_attempts visually "
                                  "servoed grasps",
            "open_loop_success_rate": "the same, open-loop reach + reflex, same placements and "
                                      "restarts",
            "grasp_gain_over_open_loop": "grasp_success_rate - open_loop_success_rate (paired)",
            "grasp_first_attempt_success_rate": "trials lifted by the first visually servoed "
                                                "grasp (no restart)",
            "open_loop_first_attempt_success_rate": "the same, open loop",
            "grasp_attempts_mean": "grasps per placement (restarts after a grasp the hand "
                                   "felt fail; cap grasp_attempts)",
            "open_loop_attempts_mean": "the same, open loop",
            "open_loop_reach_error_cm": "median palm-to-aim distance of the open-loop reach",
            "open_loop_reach_error_max_cm": "largest open-loop miss (the workspace's hard end)",
            "open_loop_reach_success_rate": "open-loop reaches within success_tolerance_m",
            "object_belief_error_cm": "median distance of the robot's self-calibrated 3-D point "
                                      "of the object (the servo targets' base) from its centre",
            "servo_steps_median": "servo steps (exploratory moves included) to align at the "
                                  "pre-grasp point",
            "servo_steps_first_vs_last": "mean servo steps of the first quarter of the trials "
                                         "over the last quarter (> 1: servoing improved)",
            "servo_steps_explored_median": "servo steps of trials that had to explore (no stored "
                                           "Jacobian near)",
            "servo_steps_recalled_median": "servo steps of trials that started from a stored "
                                           "Jacobian (what the memory saves)",
            "final_alignment_px": "median image error (largest coordinate) when aligned",
            "touch_to_close_steps": "median physics steps from first touch to both jaws "
                                    "squeezing",
            "aligned_rate": "trials that aligned within max_servo_steps",
            "found_rate": "objects the eyes found", "jacobians_stored": "image_jacobian size",
            "trials": "placements", "images_rendered": "stereo pairs rendered",
            "physics_steps": "physics steps run"}

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        return bench_problems(params, scene, robot)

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
        results = []
        self.strip: list[tuple[str, np.ndarray]] = []
        for k, (name, x, y) in enumerate(placements):
            results.append(self._trial(ctx, k, name, x, y))
            done = [r for r in results if r["found"]]
            ctx.progress(k + 1, len(placements), grasp_success_rate=float(
                np.mean([r["lifted"] for r in done])) if done else float("nan"))
        ctx.provide("image_jacobian", self.memory)
        from devstages.stages.visual_grasp.plots import plot_servo
        plot_servo(ctx, results, self.strip)
        return self._metrics(results)

    def _trial(self, ctx, k: int, name: str, x: float, y: float) -> dict:
        p, bench, world = self.params, self.bench, ctx.world
        start = bench._setup_trial(world, name, x, y)
        colour = world.experimenter.object_spec(name).colour
        seen = bench.perceive(ctx, colour)
        out = {"trial": k, "object": name, "found": seen is not None, "lifted": False,
               "open_loop_lifted": False, "servo_errors": [], "attempts": 0,
               "open_loop_attempts": 0}
        frames = [] if not self.strip else None
        if seen is None:
            ctx.log("trial", loggable_trial(out))
            return out
        if frames is not None:
            frames.append(("foveated", world.render_eyes()["left"]))
        first = seen
        out["object_belief_error_m"] = self._score_belief(world, name, seen)
        if p.compare_open_loop:  # the same approach, pushing through as far, without vision
            for attempt in range(p.grasp_attempts):
                out["open_loop_attempts"] = attempt + 1
                last = attempt + 1 == p.grasp_attempts
                lifted_hand = self._open_loop_attempt(ctx, seen, start,
                                                      out if attempt == 0 else {}, last)
                if last or (lifted_hand and bench.feels_held(world)):
                    break
                bench.withdraw(ctx, 0.0 if lifted_hand else p.via_height_m)
                seen = bench.perceive(ctx, colour, neck=seen.neck_rad, eyes=seen.eyes_rad)
                if seen is None:
                    lifted_hand = False
                    break
            if lifted_hand:
                out["open_loop_lifted"] = bench._score_hold(world, name, start)["lifted"]
            out["open_loop_first_lifted"] = bool(out["open_loop_lifted"]
                                                 and out["open_loop_attempts"] == 1)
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

    def _open_loop_attempt(self, ctx, seen, start, out: dict, last: bool) -> bool:
        """The open-loop reach + reflex: on touch, close and lift (not lifting jaws that closed
        on nothing unless it is the `last` attempt). Returns whether the hand lifted."""
        p, bench, world = self.params, self.bench, ctx.world
        grasp, pre, via, axis = bench.grasp_plan(seen.target_m)
        horizontal = np.array([axis[0], axis[1], 0.0]) / max(np.hypot(axis[0], axis[1]), 1e-9)
        push, _ = bench.family.solve(bench.family.hand_position(grasp)
                                     + p.push_through_m * horizontal, grasp)
        bench.reach_pregrasp(ctx, pre, via)
        move = bench.reach(ctx, bench.family.posture(grasp), reflex=True)
        out["open_loop_reach_error_m"] = bench._score_reach(world, start)
        if not move.touched:
            move = bench.reach(ctx, bench.family.posture(push), reflex=True)
        if not move.touched:
            return False
        return bench.close_lift_hold(ctx, move.touch_step, lift_empty=last)["lifted_hand"]

    @staticmethod
    def _score_belief(world, name: str, seen) -> float:
        """The robot's 3-D point of the object (self-calibrated stereo, what the servo's targets
        are built on) against its true centre."""
        return float(np.linalg.norm(np.asarray(seen.position_m)
                                    - world.truth.object_position(name)))

    # ---- metrics ----------------------------------------------------------------------------------
    def _metrics(self, results) -> dict[str, float]:
        p = self.params
        n = max(len(results), 1)
        lifted = np.array([r["lifted"] for r in results], float)
        ol = np.array([r["open_loop_lifted"] for r in results], float)
        first = np.array([r.get("first_lifted", False) for r in results], float)
        ol_first = np.array([r.get("open_loop_first_lifted", False) for r in results], float)
        tried = [r for r in results if r["found"]]
        ol_err = np.array([r["open_loop_reach_error_m"] for r in results
                           if "open_loop_reach_error_m" in r])
        steps = np.array([r["servo_steps"] for r in results if "servo_steps" in r], float)
        belief = [r["object_belief_error_m"] for r in results if "object_belief_error_m" in r]
        aligned = [r.get("final_alignment_px") for r in results if r.get("aligned")]
        close = [r["touch_to_close_steps"] for r in results
                 if r.get("touch_to_close_steps", -1) >= 0]
        quarter = max(1, len(steps) // 4)
        first_last = (float(np.mean(steps[:quarter]) / max(np.mean(steps[-quarter:]), 1.0))
                      if len(steps) >= 2 else float("nan"))
        nan = float("nan")
        explored = [r["servo_steps"] for r in results if r.get("explored")]
        recalled = [r["servo_steps"] for r in results
                    if "servo_steps" in r and not r.get("explored") and r.get("aligned")]
        return {
            "grasp_success_rate": float(lifted.sum() / n),
            "open_loop_success_rate": float(ol.sum() / n) if p.compare_open_loop else nan,
            "grasp_gain_over_open_loop": float((lifted.sum() - ol.sum()) / n)
            if p.compare_open_loop else nan,
            "grasp_first_attempt_success_rate": float(first.sum() / n),
            "open_loop_first_attempt_success_rate": float(ol_first.sum() / n)
            if p.compare_open_loop else nan,
            "grasp_attempts_mean": float(np.mean([r["attempts"] for r in tried]))
            if tried else nan,
            "open_loop_attempts_mean": float(np.mean([r["open_loop_attempts"] for r in tried]))
            if tried and p.compare_open_loop else nan,
            "open_loop_reach_error_cm": 100 * float(np.median(ol_err)) if len(ol_err) else nan,
            "open_loop_reach_error_max_cm": 100 * float(np.max(ol_err)) if len(ol_err) else nan,
            "open_loop_reach_success_rate": float(np.sum(ol_err <= p.success_tolerance_m) / n)
            if len(ol_err) else nan,
            "object_belief_error_cm": 100 * float(np.median(belief)) if belief else nan,
            "servo_steps_median": float(np.median(steps)) if len(steps) else nan,
            "servo_steps_first_vs_last": first_last,
            "servo_steps_explored_median": float(np.median(explored)) if explored else nan,
            "servo_steps_recalled_median": float(np.median(recalled)) if recalled else nan,
            "final_alignment_px": float(np.median(aligned)) if aligned else nan,
            "touch_to_close_steps": float(np.median(close)) if close else nan,
            "aligned_rate": float(len(aligned) / n),
            "found_rate": float(np.mean([r["found"] for r in results])) if results else nan,
            "jacobians_stored": float(len(self.memory)),
            "trials": float(len(results)),
            "images_rendered": float(self.bench.images),
            "physics_steps": float(self.bench.physics_steps),
        }
