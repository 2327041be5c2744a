"""Stage `visual_grasp`: visual control of grasp (seed section 4.2, second stage of object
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
4. reflex: close, lift, hold; success = the object stays >= 5 cm up for 1 s, held by friction.

Logged: `/<label>/servo` (every servo step: phase, y, y*, error, Jacobian condition number,
touch), `/<label>/touch`, `/<label>/trial`, `/<label>/eyes/*` images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.broyden import (LAWS, BroydenServo, JacobianMemory, condition_number,
                                       exploratory_jacobian)
from devstages.control.reflex_grasp import touched
from devstages.core.stage import Stage, param
from devstages.perception.blobs import find_blob
from devstages.perception.camera import project
from devstages.stages.grasp_bench import GraspBench, GraspBenchParams
from devstages.stages.reach import ReachStage


@dataclass(frozen=True)
class VisualGraspParams(GraspBenchParams):
    trials: int = param(20, min=1, help="randomized placements (each perceived by the robot)")
    compare_open_loop: bool = param(True, help="also run the open-loop grasp on each placement")
    law: str = param("exponential", choices=LAWS, help="convergence profile g of the control law")
    gain: float = param(0.6, min=0.01, max=1.0, help="exponential law: fraction of J^+ e per step")
    linear_speed_rad: float = param(0.05, min=0.001, unit="rad",
                                    help="linear law: step length in joint space")
    max_step_rad: float = param(0.15, min=0.001, unit="rad", help="cap on one servo step")
    broyden_alpha: float = param(0.5, min=0.0, max=1.0, help="Broyden update rate")
    min_update_rad: float = param(0.004, min=0.0, unit="rad",
                                  help="moves shorter than this do not update J (pixel noise "
                                       "would dominate dy)")
    initial_jacobian: str = param("explore", choices=("explore", "model"),
                                  help="without a stored Jacobian nearby: three exploratory "
                                       "moves, or the robot's own kinematic and camera model")
    explore_step_rad: float = param(0.04, min=0.001, unit="rad", help="exploratory move size")
    memory_radius: float = param(0.12, min=0.0, unit="rad",
                                 help="a stored Jacobian is reused within this distance in head "
                                      "fixation coordinates (0: never reuse)")
    align_tolerance_px: float = param(1.5, min=0.0, unit="px",
                                      help="largest coordinate error that counts as aligned at "
                                           "the pre-grasp point")
    max_servo_steps: int = param(20, min=1, help="servo steps to align (cap)")
    approach_step_m: float = param(0.012, min=0.001, unit="m",
                                   help="how far the servo target slides forward per step")
    max_approach_steps: int = param(14, min=1, help="servo steps of the approach (cap)")
    blocked_rad: float = param(0.03, min=0.0, unit="rad",
                               help="an approach move that stops this far from its command, "
                                    "twice in a row, is felt as contact (proprioception) and "
                                    "triggers the reflex like touch")
    max_store_condition: float = param(200.0, min=1.0,
                                       help="a refined Jacobian more ill-conditioned than this is "
                                            "not kept in the image_jacobian memory")
    move_timeout_s: float = param(0.4, min=0.02, unit="s", help="time allowed for a servo move")


def _blob_uv(images, colour_rgb) -> np.ndarray | None:
    uv = []
    for eye in ("left", "right"):
        blob = find_blob(images[eye], colour_rgb)
        if blob is None:
            return None
        uv.append(blob.centroid_px)
    return np.concatenate(uv)


class VisualGraspStage(Stage):
    name = "visual_grasp"
    Params = VisualGraspParams
    requires = ("arm_head_map",)
    provides = ("image_jacobian",)
    default_gate = {"grasp_success_rate": {"min": 0.9},
                    "grasp_gain_over_open_loop": {"min": 0.05}}
    summary = "arm-head map to the object's vicinity, Broyden visual servoing, reflex grasp"
    retry_keeps_learning = True  # the image_jacobian memory carries over to a retry

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("grasp_success_rate", "open_loop_success_rate", "grasp_gain_over_open_loop",
                "open_loop_reach_error_cm", "open_loop_reach_error_max_cm",
                "open_loop_reach_success_rate", "servo_steps_median",
                "servo_steps_first_vs_last", "servo_steps_explored_median",
                "servo_steps_recalled_median", "final_alignment_px", "touch_to_close_steps",
                "aligned_rate", "found_rate", "jacobians_stored", "trials", "images_rendered",
                "physics_steps")

    @classmethod
    def metric_help(cls):
        return {
            "grasp_success_rate": "trials whose object rose >= success_rise_m and stayed up for "
                                  "hold_s (truth), visually servoed",
            "open_loop_success_rate": "the same, open-loop reach + reflex, same placements",
            "grasp_gain_over_open_loop": "grasp_success_rate - open_loop_success_rate (paired)",
            "open_loop_reach_error_cm": "median palm-to-aim distance of the open-loop reach",
            "open_loop_reach_error_max_cm": "largest open-loop miss (the workspace's hard end)",
            "open_loop_reach_success_rate": "open-loop reaches within success_tolerance_m",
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
        return ReachStage.check_params(params, scene, robot)

    def __init__(self, params, ctx) -> None:
        super().__init__(params, ctx)
        self.bench: GraspBench | None = None
        self.memory: JacobianMemory | None = None

    # ---- one trial --------------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        if self.bench is None:
            self.bench = GraspBench(p, ctx)
            self.memory = JacobianMemory(p.memory_radius, self.bench.family.servo_joints)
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
        from devstages.stages.visual_grasp_plots import plot_servo
        plot_servo(ctx, results, self.strip)
        return self._metrics(results)

    def _trial(self, ctx, k: int, name: str, x: float, y: float) -> dict:
        p, bench, world = self.params, self.bench, ctx.world
        start = bench._setup_trial(world, name, x, y)
        colour = world.experimenter.object_spec(name).colour
        seen = bench.perceive(ctx, colour)
        out = {"trial": k, "object": name, "found": seen is not None, "lifted": False,
               "open_loop_lifted": False, "servo_errors": []}
        frames = [] if not self.strip else None
        if seen is None:
            ctx.log("trial", out)
            return out
        if frames is not None:
            frames.append(("foveated", world.render_eyes()["left"]))
        grasp, pre, via, axis = bench.grasp_plan(seen.target_m)
        if p.compare_open_loop:  # the same approach, pushing through as far, without vision
            horizontal = np.array([axis[0], axis[1], 0.0]) / max(np.hypot(axis[0], axis[1]), 1e-9)
            push, _ = bench.family.solve(bench.family.hand_position(grasp)
                                         + p.push_through_m * horizontal, grasp)
            bench.reach_pregrasp(ctx, pre, via)
            move = bench.reach(ctx, bench.family.posture(grasp), reflex=True)
            out["open_loop_reach_error_m"] = bench._score_reach(world, start)
            if not move.touched:
                move = bench.reach(ctx, bench.family.posture(push), reflex=True)
            if move.touched:
                bench.close_lift_hold(ctx, move.touch_step)
                out["open_loop_lifted"] = bench._score_hold(world, name, start)["lifted"]
            start = bench._setup_trial(world, name, x, y)  # the same placement again
            bench.move_head(world, seen.neck_rad, seen.eyes_rad)
        bench.reach_pregrasp(ctx, pre, via)
        if frames is not None:
            frames.append(("open-loop reach", world.render_eyes()["left"]))
        self._blocked = False
        servo = self._servo(ctx, k, seen, pre, frames)
        out.update(servo)
        if servo["touched"]:
            out.update(bench.close_lift_hold(ctx, servo["touch_step"]))
            if frames is not None:
                frames.append(("lifted", world.render_eyes()["left"]))
            out.update(bench._score_hold(world, name, start))
        if frames is not None and out["lifted"]:
            self.strip = frames
        ctx.log("trial", {key: v for key, v in out.items() if key != "servo_errors"})
        return out

    # ---- the servo loop ---------------------------------------------------------------------------
    def _desired_px(self, world, eyes, seen, servo_q, distance_m) -> np.ndarray:
        """y*: where the marker must appear for the palm centre to be `distance_m` back along the
        hand axis from the object (own kinematics for the marker-to-palm offset)."""
        f, bench = self.bench.family, self.bench
        q = f.posture(servo_q)
        offset = bench.marker_chain.position(q) - bench.hand_chain.position(q)
        axis = f.approach_axis(servo_q)
        if distance_m < 0.0:  # pushing through: horizontally, so the jaws do not dig into the table
            axis = np.array([axis[0], axis[1], 0.0]) / max(np.hypot(axis[0], axis[1]), 1e-9)
        aim = (seen.position_m + np.array([0.0, 0.0, self.params.grasp_height_m])
               - distance_m * axis + offset)
        return np.concatenate([project(aim, eyes[e], world.camera_intrinsics(e))[0][0]
                               for e in ("left", "right")]) + seen.image_offset_px

    def _model_jacobian(self, world, eyes, servo_q) -> np.ndarray:
        f, h = self.bench.family, 1e-3
        def marker_px(s):
            m = self.bench.marker_chain.position(f.posture(s))
            return np.concatenate([project(m, eyes[e], world.camera_intrinsics(e))[0][0]
                                   for e in ("left", "right")])
        base = marker_px(servo_q)
        cols = [(marker_px(servo_q + h * np.eye(3)[i]) - base) / h for i in range(3)]
        f.posture(servo_q)
        return np.stack(cols, axis=1)

    def _look(self, ctx) -> tuple[np.ndarray | None, dict]:
        images = ctx.world.render_eyes()
        self.bench.images += 1
        ctx.log_images("eyes", images)
        return _blob_uv(images, self.bench.colours["magenta"]), images

    def _move(self, ctx, servo_q) -> tuple[bool, int]:
        """Command a servo posture and wait until the joints stop; (touched, touch step)."""
        world, bench, p = ctx.world, self.bench, self.params
        q = bench.family.posture(servo_q)
        self._blocked = False
        world.command_joints("arm", q)
        for k in range(max(1, int(round(p.move_timeout_s / (6 * world.dt_s))))):
            bench._step(world, 6)
            if touched(world.touch(), p.touch_threshold_n):
                world.command_joints("arm", world.read_joints("arm"))
                return True, bench.physics_steps
            # settled: the joints stopped (velocity readings carry no encoder noise here, and
            # a noisy position reading would keep a tolerance test waiting for the timeout)
            if k >= 2 and np.max(np.abs(world.read_joint_velocities("arm"))) < 0.02:
                # stopped short of the command: something the touch pads do not cover (the
                # palm's edge, the wrist) holds the arm; the joints feel it
                self._blocked = bool(np.max(np.abs(world.read_joints("arm") - q))
                                     > p.blocked_rad)
                break
        return False, -1

    def _servo(self, ctx, k, seen, pre, frames) -> dict:
        p, world, bench = self.params, ctx.world, self.bench
        eyes = self.bench.eye_model(world)
        theta = np.array(pre, dtype=float)
        res = {"touched": False, "touch_step": -1, "aligned": False, "servo_steps": 0,
               "servo_errors": [], "explored": False}
        y, _ = self._look(ctx)
        if y is None:
            return res
        jac = self.memory.recall(seen.head_coords) if p.memory_radius > 0 else None
        if jac is None and p.initial_jacobian == "model":
            jac = self._model_jacobian(world, eyes, theta)
        if jac is None:  # three exploratory moves, one per servo joint
            moves, responses = [], []
            for i in range(3):
                step = p.explore_step_rad * np.eye(3)[i]
                hit, _ = self._move(ctx, theta + step)
                y_new, _ = self._look(ctx)
                res["servo_steps"] += 1
                if y_new is None or hit:
                    return res
                moves.append(step)
                responses.append(y_new - y)
                theta, y = theta + step, y_new
            jac = exploratory_jacobian(moves, responses)
            res["explored"] = True
        servo = BroydenServo(jac, alpha=p.broyden_alpha, law=p.law, gain=p.gain,
                             speed=p.linear_speed_rad, max_step=p.max_step_rad)
        distance, phase, blocked_steps = p.pregrasp_distance_m, "align", 0
        lower, upper = bench.family.servo_lower(), bench.family.servo_upper()
        for step_index in range(p.max_servo_steps + p.max_approach_steps):
            target = self._desired_px(world, eyes, seen, theta, distance)
            error = target - y
            worst = float(np.max(np.abs(error)))
            res["servo_errors"].append(worst)
            ctx.log("servo", {"trial": k, "step": step_index, "phase": phase, "y_px": y.tolist(),
                              "y_target_px": target.tolist(), "error_px": worst,
                              "condition": servo.condition, "touch": world.touch()})
            if step_index == 0:  # the object's stereo point the servo target is built on
                ctx.log_beliefs("servo_target", [{"id": k, "position_m": seen.position_m,
                                                  "colour": "magenta", "label": f"trial {k}"}])
            if phase == "align":
                if worst <= p.align_tolerance_px:
                    phase, res["aligned"], res["final_alignment_px"] = "approach", True, worst
                    if frames is not None:
                        frames.append(("aligned", world.render_eyes()["left"]))
                elif res["servo_steps"] >= p.max_servo_steps:
                    res["final_alignment_px"] = worst
                    break
                else:
                    res["servo_steps"] += 1
            if phase == "approach":
                distance = max(distance - p.approach_step_m, -p.push_through_m)
                error = self._desired_px(world, eyes, seen, theta, distance) - y
            theta_new = np.clip(theta + servo.command(error), lower, upper)
            hit, when = self._move(ctx, theta_new)
            blocked_steps = blocked_steps + 1 if (phase == "approach" and self._blocked) else 0
            if not hit and blocked_steps >= 2:  # held twice in the approach: contact felt
                hit, when = True, bench.physics_steps
                res["touched_by"] = "blocked"
            if hit:
                res.update(touched=True, touch_step=when)
                if frames is not None:
                    frames.append(("touch", world.render_eyes()["left"]))
                break
            y_new, _ = self._look(ctx)
            if y_new is None:  # the marker was not seen (pixel noise, the object in front): look again
                y_new, _ = self._look(ctx)
            if y_new is None:
                break
            dtheta = theta_new - theta
            # a blocked move (the arm did not get there) says nothing about J: skip it
            arrived = np.max(np.abs(world.read_joints("arm")
                                    - bench.family.posture(theta_new))) < 0.03
            if arrived and np.linalg.norm(dtheta) >= p.min_update_rad:
                servo.observe(dtheta, y_new - y)
            theta, y = theta_new, y_new
        res["condition"] = condition_number(servo.jacobian)
        if res["condition"] <= p.max_store_condition:
            self.memory.store(seen.head_coords, servo.jacobian)
        return res

    # ---- metrics ----------------------------------------------------------------------------------
    def _metrics(self, results) -> dict[str, float]:
        p = self.params
        n = max(len(results), 1)
        lifted = np.array([r["lifted"] for r in results], float)
        ol = np.array([r["open_loop_lifted"] for r in results], float)
        ol_err = np.array([r["open_loop_reach_error_m"] for r in results
                           if "open_loop_reach_error_m" in r])
        steps = np.array([r["servo_steps"] for r in results if "servo_steps" in r], float)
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
            "open_loop_reach_error_cm": 100 * float(np.median(ol_err)) if len(ol_err) else nan,
            "open_loop_reach_error_max_cm": 100 * float(np.max(ol_err)) if len(ol_err) else nan,
            "open_loop_reach_success_rate": float(np.sum(ol_err <= p.success_tolerance_m) / n)
            if len(ol_err) else nan,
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
