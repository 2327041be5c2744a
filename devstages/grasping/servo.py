"""The visual servo of a grasp (D5.2 section 4.2): uncalibrated, closed loop, on the hand marker's
pixel positions in both eyes, with the Broyden-refined image Jacobian over the grasp family's
three servo joints. One instance per bench: its `memory` (the `image_jacobian` product) keeps
improving across trials and across the stages that grasp (visual_grasp, imitate_task)."""

from __future__ import annotations

import numpy as np

from devstages.control.broyden import (BroydenServo, JacobianMemory, condition_number,
                                       exploratory_jacobian)
from devstages.perception.blobs import find_blob
from devstages.perception.camera import project
from devstages.topic_schema import named


def marker_uv(images, colour_rgb) -> np.ndarray | None:
    """The marker's centroid in both eyes, (u_l, v_l, u_r, v_r), or None if an eye misses it."""
    uv = []
    for eye in ("left", "right"):
        blob = find_blob(images[eye], colour_rgb)
        if blob is None:
            return None
        uv.append(blob.centroid_px)
    return np.concatenate(uv)


class VisualServo:
    """Drives the hand to a perceived object by visual servoing; params are VisualGraspParams."""

    def __init__(self, params, bench, memory: JacobianMemory) -> None:
        self.params, self.bench, self.memory = params, bench, memory
        self._blocked = False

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
        return marker_uv(images, self.bench.colours["magenta"]), images

    def _move(self, ctx, servo_q) -> tuple[bool, int]:
        """Command a servo posture and wait until the joints stop; (touched, touch step)."""
        world, bench, p = ctx.world, self.bench, self.params
        q = bench.family.posture(servo_q)
        self._blocked = False
        world.command_joints("arm", q)
        for k in range(max(1, int(round(p.move_timeout_s / (6 * world.dt_s))))):
            if bench.step_feeling(world, 6):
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

    def run(self, ctx, k, seen, pre, frames=None, *, recall: bool = True) -> dict:
        """Align the hand marker with y* at the pre-grasp point, then slide the target forward
        until touch (or a blocked approach); refine the Jacobian, and store it if it aligned the
        hand (a Jacobian that never brought the marker to y* would mislead the trials that recall
        it). `recall` False: do not start from the memory (explore, or the model)."""
        p = self.params
        self._blocked = False
        eyes = self.bench.eye_model(ctx.world)
        theta = np.array(pre, dtype=float)
        res = {"touched": False, "touch_step": -1, "aligned": False, "servo_steps": 0,
               "probes": 0, "servo_errors": [], "explored": False}
        y, _ = self._look(ctx)
        if y is None:
            return res
        start = self._start_jacobian(ctx, eyes, seen, theta, y, res, recall)
        if start is None:  # the exploration lost the marker or touched something
            return res
        jac, theta, y = start
        servo = BroydenServo(jac, alpha=p.broyden_alpha, law=p.law, gain=p.gain,
                             speed=p.linear_speed_rad, max_step=p.max_step_rad)
        self._align_and_approach(ctx, k, eyes, seen, servo, theta, y, res, frames)
        res["condition"] = condition_number(servo.jacobian)
        if res["aligned"] and res["condition"] <= p.max_store_condition:
            self.memory.store(seen.head_coords, servo.jacobian)
        return res

    def _start_jacobian(self, ctx, eyes, seen, theta, y, res, recall: bool):
        """The Jacobian the servo starts from: the memory's near the head's fixation (with
        `recall`), else the own model's (initial_jacobian: model), else one from three
        exploratory moves; (jacobian, servo joints, marker pixels) after them, or None when an
        exploratory move touched something or lost the marker."""
        p = self.params
        jac = self.memory.recall(seen.head_coords) if p.memory_radius > 0 and recall else None
        if jac is None and p.initial_jacobian == "model":
            jac = self._model_jacobian(ctx.world, eyes, theta)
        if jac is not None:
            return jac, theta, y
        moves, responses = [], []
        for i in range(3):  # one exploratory move per servo joint
            step = p.explore_step_rad * np.eye(3)[i]
            hit, _ = self._move(ctx, theta + step)
            y_new, _ = self._look(ctx)
            res["servo_steps"] += 1  # the exploratory moves count as steps, and apart as probes
            res["probes"] += 1
            if y_new is None or hit:
                return None
            moves.append(step)
            responses.append(y_new - y)
            theta, y = theta + step, y_new
        res["explored"] = True
        return exploratory_jacobian(moves, responses), theta, y

    def _align_and_approach(self, ctx, k, eyes, seen, servo, theta, y, res, frames) -> None:
        """The closed loop: Broyden steps towards y* until aligned within align_tolerance_px,
        then the target slides forward each step (through the object by up to push_through_m)
        until touch, an approach held twice (a touch the pads do not feel), the marker lost
        or the steps run out; the outcome goes into `res`."""
        p, world, bench = self.params, ctx.world, self.bench
        distance, phase, blocked_steps = p.pregrasp_distance_m, "align", 0
        lower, upper = bench.family.servo_lower(), bench.family.servo_upper()
        for step_index in range(p.max_servo_steps + p.max_approach_steps):
            target = self._desired_px(world, eyes, seen, theta, distance)
            error = target - y
            worst = float(np.max(np.abs(error)))
            res["servo_errors"].append(worst)
            ctx.log("servo", {"trial": k, "step": step_index, "phase": phase, "y_px": y.tolist(),
                              "y_target_px": target.tolist(), "error_px": worst,
                              "condition": servo.condition, "touch": named(world.touch(), "force_n")})
            if step_index == 0:  # the object's stereo point the servo target is built on
                ctx.log_beliefs("servo_target", [{"id": k, "position_m": seen.position_m,
                                                  "colour": "magenta", "label": f"trial {k}"}])
            if phase == "align":
                phase = self._align_phase(world, worst, res, frames)
                if phase is None:
                    break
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
            self._observe(world, servo, theta, theta_new, y, y_new)
            theta, y = theta_new, y_new

    def _align_phase(self, world, worst: float, res: dict, frames) -> str | None:
        """After an align step's error `worst` (px): "approach" once aligned, "align" while
        steps remain, None when they ran out."""
        p = self.params
        if worst <= p.align_tolerance_px:
            res["aligned"], res["final_alignment_px"] = True, worst
            if frames is not None:
                frames.append(("aligned", world.render_eyes()["left"]))
            return "approach"
        if res["servo_steps"] >= p.max_servo_steps:
            res["final_alignment_px"] = worst
            return None
        res["servo_steps"] += 1
        return "align"

    def _observe(self, world, servo, theta, theta_new, y, y_new) -> None:
        """Broyden's update from a move and the marker's response to it; a blocked move (the
        arm did not get there) says nothing about J: skipped, as is one too small to tell."""
        dtheta = theta_new - theta
        arrived = np.max(np.abs(world.read_joints("arm")
                                - self.bench.family.posture(theta_new))) < 0.03
        if arrived and np.linalg.norm(dtheta) >= self.params.min_update_rad:
            servo.observe(dtheta, y_new - y)

    def grasp(self, ctx, k, seen, attempts: int = 1, frames=None) -> dict:
        """Reach the pre-grasp point (the arm-head map), servo, reflex; after a grasp the hand
        felt fail (no touch, jaws that closed on nothing, or nothing between them after the lift)
        withdraw, foveate the object again (it may have rolled) and restart, up to `attempts`
        grasps: D5.2's infant "restarts the grasp". Returns the first servo's figures, the
        first close's, and `attempts`, `grasp_touched` (the last grasp touched and lifted
        something: what to score) and `held_felt`."""
        bench, world = self.bench, ctx.world
        out: dict = {}
        touched_now = held = False
        recall = True
        for attempt in range(attempts):
            last = attempt + 1 == attempts
            _, pre, via, _ = bench.grasp_plan(seen.target_m)
            bench.reach_pregrasp(ctx, pre, via)
            if frames is not None and attempt == 0:
                frames.append(("open-loop reach", world.render_eyes()["left"]))
            servo = self.run(ctx, k, seen, pre, frames if attempt == 0 else None, recall=recall)
            recall = bool(servo["aligned"])  # a restart after a servo that never aligned explores
            if attempt == 0:  # the servo figures are those of the placement's first approach
                out.update(servo)
            else:
                out["servo_errors"] = out["servo_errors"] + servo["servo_errors"]
            touched_now, lifted_hand = bool(servo["touched"]), False
            if touched_now:
                closed = bench.close_lift_hold(ctx, servo["touch_step"], lift_empty=last)
                if attempt == 0:
                    out.update(closed)
                lifted_hand = closed["lifted_hand"]
            held = lifted_hand and bench.feels_held(world)
            ctx.log("attempt", {"trial": k, "attempt": attempt + 1, "touched": touched_now,
                                "touched_by": servo.get("touched_by", "touch" if touched_now
                                                        else "none"),
                                "aligned": bool(servo["aligned"]), "held_felt": held,
                                "servo_steps": servo["servo_steps"],
                                "object_belief_m": np.asarray(seen.position_m).tolist(),
                                "touch": named(world.touch(), "force_n")})
            if held or last:
                touched_now = touched_now and lifted_hand
                break
            bench.withdraw(ctx, 0.0 if lifted_hand else bench.p.via_height_m)
            seen = bench.perceive(ctx, seen.colour, neck=seen.neck_rad, eyes=seen.eyes_rad)
            if seen is None:  # out of sight now (rolled away): nothing more to try
                touched_now = False
                break
        out.update(attempts=attempt + 1, grasp_touched=touched_now, held_felt=held)
        return out
