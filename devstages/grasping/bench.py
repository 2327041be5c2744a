"""The workbench the `reach` and `visual_grasp` stages share: trial set-up, finding the object with
the eyes, the open-loop reach through the arm-head map, the reflex grasp, and the scoring.

What the robot uses: rendered eye images (colour blobs), its joint readings, its own (possibly
wrong) kinematic chains, the arm-head map, and its touch sensors. Ground truth is read only in the
`_setup_trial*` and `_score*` functions.

The open-loop reach (D5.2's crude reach, no correction): the object is foveated; its head
coordinates go through the arm-head map to the posture that would put the hand *marker* on it;
the robot's own kinematics of that posture says where, in its own model's frame, that is
(`target_m`): learned in joint space, so a wrong stereo depth does not enter. The palm, not the
marker, must go there: the grasp posture puts the palm centre at `target_m` (the marker-to-palm
offset comes from the robot's own kinematics). The multimodal VITE controller moves the arm to a
pre-grasp point `pregrasp_distance_m` back along the hand's axis, then along the axis to the
target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import GazeGains
from devstages.control.gaze_loop import EYES, NECK, Fixator
from devstages.control.multimodal import MultimodalReacher, ReachingGains
from devstages.control.reflex_grasp import GraspFamily, touched
from devstages.grasping.params import GraspBenchParams
from devstages.perception.camera import project
from devstages.perception.head_calibration import correction_from_babbling
from devstages.topic_schema import named


@dataclass
class Perceived:
    """An object as the robot found it (no ground truth)."""

    colour: str
    head_coords: np.ndarray
    neck_rad: np.ndarray
    eyes_rad: np.ndarray
    fixation_m: np.ndarray     # stereo estimate, own head model (head_coords come from it)
    target_m: np.ndarray       # where the map says the hand should go, own arm model frame
    images: int
    position_m: np.ndarray = None  # best 3-D estimate: fixation_m self-calibrated
    # measured object centroids (left u, v, right u, v) minus where the robot's eye model puts
    # position_m: what the model gets wrong there (a head's eyes sit slightly askew: 1-3 px of
    # vertical disparity no eye movement removes). Servo targets near the object are model
    # projections plus this.
    image_offset_px: np.ndarray = field(default_factory=lambda: np.zeros(4))


@dataclass
class Movement:
    steps: int = 0
    touched: bool = False
    touch_step: int = -1       # physics step count at first touch (world steps since start)
    physics_steps: int = 0
    frames: list = field(default_factory=list)


class GraspBench:
    """Per-stage helper; one per stage object, built lazily on the first attempt."""

    def __init__(self, params: GraspBenchParams, ctx) -> None:
        from devstages.palette import COLOURS
        self.p = params
        world = ctx.world
        self.colours = COLOURS
        self.arm_names = tuple(world.groups["arm"].joint_names)
        self.hand_chain = world.chain("hand")
        self.marker_chain = world.chain("hand_marker")
        self.family = GraspFamily(self.hand_chain, self.arm_names,
                                  held=(("shoulder_abduction", params.held_abduction_rad),),
                                  approach_down_rad=params.approach_down_rad)
        self.map = ctx.products.get("arm_head_map")
        # the head model's 3-D points, corrected by what babbling taught (as the near-space map)
        self.correction = correction_from_babbling(self.map, self.marker_chain) \
            if params.self_calibration and self.map is not None and self.map.samples > 0 \
            else None
        names = params.objects or tuple(
            n for n in world.experimenter.object_names()
            if not world.experimenter.object_spec(n).kinematic)
        self.object_names = tuple(names)
        self.fixators: dict[str, Fixator] = {}
        self.images = 0
        self.physics_steps = 0
        self.gains = ReachingGains(controller="multimodal", alpha=params.vite_alpha,
                                   beta=params.vite_beta,
                                   cartesian_influence=params.cartesian_influence)

    # ---- trial set-up (experimenter; truth allowed) -------------------------------------------
    def placements(self, rng: np.random.Generator) -> list[tuple[str, float, float]]:
        p = self.p
        out = []
        for k in range(p.trials):
            name = self.object_names[k % len(self.object_names)]
            out.append((name, float(rng.uniform(*p.region_x_m)), float(rng.uniform(*p.region_y_m))))
        return out

    def _setup_trial(self, world, name: str, x_m: float, y_m: float) -> np.ndarray:
        """Robot at home, hand open, only `name` on the table at (x, y); returns where it is."""
        for other in world.experimenter.object_names():
            if other != name:
                world.experimenter.hide(other)
        for group, q in world.home().items():
            world.set_joints(group, q)
        world.set_joints("arm", np.array(self.p.arm_rest_rad))
        world.experimenter.place(name, world.experimenter.resting_position_m(name, x_m, y_m))
        self._step(world, 30)
        return world.truth.object_position(name)

    def _step(self, world, n: int) -> None:
        world.step(n)
        self.physics_steps += n

    def step_feeling(self, world, n: int) -> bool:
        """Up to n physics steps, the touch sensors read after every one; stops at (and returns
        True on) the first step a sensor fires. A 50 g ball the palm meets at a few cm/s is
        kicked away within a few steps of the first touch (4 N on the palm for one step, gone
        two steps later): read only every few steps, the touch is missed and the ball rolls off
        while the hand, feeling nothing, servos on to where it was."""
        for _ in range(n):
            self._step(world, 1)
            if touched(world.touch(), self.p.touch_threshold_n):
                return True
        return False

    # ---- perception ---------------------------------------------------------------------------
    def fixator(self, world, colour: str) -> Fixator:
        if colour not in self.fixators:
            self.fixators[colour] = Fixator(world, self.colours[colour],
                                            self.p.gaze_control_period_s, GazeGains())
        return self.fixators[colour]

    def perceive(self, ctx, colour: str, *, neck=None, eyes=None) -> Perceived | None:
        """Foveate the object of this colour (from the given head posture if known)."""
        world, p = ctx.world, self.p
        fix = self.fixator(world, colour)
        if neck is not None:
            self.move_head(world, neck, eyes)
        fix.reset()
        before = fix.images_rendered
        found = False
        for step in range(p.max_fixation_steps):
            obs = fix.step()
            self.physics_steps += fix.steps_per_control
            ctx.log_images("eyes", obs.images)
            if obs.detected_error_px(fix.head) <= p.fixation_tolerance_px:
                found = True
                break
        used = fix.images_rendered - before
        self.images += used
        if not found:
            return None
        point = fix.fixation_point().point_m
        position = self.correction.apply(point) if self.correction is not None else point
        offset = self._image_offset_px(world, obs, position)
        if self.map is None:  # no map: the robot's own stereo estimate (documented fallback)
            head = np.full(3, np.nan)
            target = point
        else:
            head = self.map.frame.coords(point)
            up = np.array([0.0, 0.0, self.p.map_query_up_m])
            query = self.map.frame.coords(point + up)
            target = self.marker_chain.position(self.map.arm_for_head(query)) - up
        return Perceived(colour, head, world.read_joints(NECK), world.read_joints(EYES), point,
                         target, used, position, offset)

    @staticmethod
    def eye_model(world) -> dict:
        """The robot's own eye poses at the head posture it commanded (no encoder noise)."""
        return world.eye_poses({NECK: world.commanded_joints(NECK),
                                EYES: world.commanded_joints(EYES)})

    def _image_offset_px(self, world, obs, point_m) -> np.ndarray:
        eyes = self.eye_model(world)
        out = []
        for eye in ("left", "right"):
            model_px = project(point_m, eyes[eye], world.camera_intrinsics(eye))[0][0]
            out.append(obs.blobs[eye].centroid_px - model_px)
        return np.concatenate(out)

    def move_head(self, world, neck, eyes) -> None:
        world.command_joints(NECK, neck)
        world.command_joints(EYES, eyes)
        self._step(world, int(round(0.5 / world.dt_s)))

    # ---- arm motion ---------------------------------------------------------------------------
    def grasp_plan(self, target_m) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Servo-joint values of the grasp, pre-grasp and via postures, and the approach axis."""
        f = self.family
        start = f.servo_of(self.family_start())
        target_m = np.asarray(target_m, dtype=float) + np.array([0.0, 0.0, self.p.grasp_height_m])
        grasp, _ = f.solve(target_m, start)
        axis = f.approach_axis(grasp)
        pre_point = target_m - self.p.pregrasp_distance_m * axis
        pre, _ = f.solve(pre_point, grasp)
        via, _ = f.solve(pre_point + np.array([0.0, 0.0, self.p.via_height_m]), pre)
        return grasp, pre, via, axis

    def reach_pregrasp(self, ctx, pre, via) -> None:
        """Open loop: over the via point down to the pre-grasp posture."""
        self.reach(ctx, self.family.posture(via))
        self.reach(ctx, self.family.posture(pre))

    def family_start(self) -> np.ndarray:
        q = np.zeros(len(self.arm_names))
        q[self.family.servo_idx] = (0.8, -0.3, 1.0)
        return q

    def reach(self, ctx, q_target, *, reflex: bool = False, frames_every: int = 0) -> Movement:
        """Multimodal VITE from the current posture to q_target (joint and Cartesian targets
        coherent); with `reflex`, stops as soon as a touch sensor fires."""
        world, p = ctx.world, self.p
        reacher = MultimodalReacher(self.hand_chain, self.gains)
        q_now = world.read_joints("arm")
        reacher.theta = np.clip(q_now, reacher.lower, reacher.upper)
        reacher.x = self.hand_chain.position(reacher.theta)
        reacher.theta_target = np.asarray(q_target, dtype=float)
        reacher.target = self.hand_chain.position(reacher.theta_target)
        reacher.start_distance_m = float(np.linalg.norm(reacher.target - reacher.x))
        n = max(1, int(round(p.reach_control_period_s / world.dt_s)))
        move = Movement()
        for k in range(p.max_reach_steps):
            world.command_joints("arm", reacher.step())
            before = self.physics_steps
            felt = reflex and self.step_feeling(world, n)
            if not reflex:
                self._step(world, n)
            move.steps += 1
            move.physics_steps += self.physics_steps - before
            if felt:
                move.touched, move.touch_step = True, self.physics_steps
                world.command_joints("arm", world.read_joints("arm"))
                break
            if (np.max(np.abs(reacher.theta - reacher.theta_target)) < 2e-3
                    and np.linalg.norm(reacher.v_theta) < 1e-4):
                break
        if not move.touched:
            self._step(world, int(round(0.1 / world.dt_s)))  # let the servos catch up
        return move

    def close_lift_hold(self, ctx, touch_step: int, *, lift_empty: bool = True) -> dict:
        """The reflex: close (counting physics steps from first touch until both jaws squeeze),
        lift with the robot's own kinematics, hold. With `lift_empty` False, a hand whose jaws
        closed without both pressing on something (it felt the grasp fail) does not lift."""
        world, p = ctx.world, self.p
        world.command_joints("hand", world.groups["hand"].upper_rad)
        close_steps = -1
        for _ in range(int(round(0.6 / world.dt_s / 6))):
            self._step(world, 6)
            t = world.touch()
            if min(t.get("fingers", 0.0), t.get("thumb", 0.0)) > p.touch_threshold_n:
                close_steps = self.physics_steps - touch_step
                break
        self._step(world, 24)
        ctx.log("touch", {"phase": "closed", "pads": named(world.touch(), "force_n")})
        if not lift_empty and close_steps < 0 and not self.feels_held(world):
            return {"touch_to_close_steps": close_steps, "lifted_hand": False}
        q = world.read_joints("arm")
        servo = self.family.servo_of(q)
        lift, _ = self.family.solve(self.family.hand_position(servo) + np.array([0, 0, p.lift_m]),
                                    servo)
        self.reach(ctx, self.family.posture(lift))
        return {"touch_to_close_steps": close_steps, "lifted_hand": True}

    def feels_held(self, world) -> bool:
        """The robot's own verdict on a grasp, after the lift: both jaws still press on something
        (the touch sensors; nothing but the object can be between them up in the air)."""
        t = world.touch()
        return min(t.get("fingers", 0.0), t.get("thumb", 0.0)) > self.p.touch_threshold_n

    def withdraw(self, ctx, up_m: float, open_s: float = 0.3) -> None:
        """After a grasp the hand felt fail: open it (for `open_s`), raise it `up_m` from where it
        is (clear of the object), and return the arm to its rest posture, out of the eyes' view."""
        world = ctx.world
        world.command_joints("hand", world.groups["hand"].lower_rad)
        self._step(world, int(round(open_s / world.dt_s)))
        servo = self.family.servo_of(world.read_joints("arm"))
        if up_m > 0.0:
            up, _ = self.family.solve(self.family.hand_position(servo)
                                      + np.array([0.0, 0.0, up_m]), servo)
            self.reach(ctx, self.family.posture(up))
        self.reach(ctx, np.array(self.p.arm_rest_rad))

    # ---- scoring (truth allowed) ----------------------------------------------------------------
    def _score_reach(self, world, start_m) -> float:
        """Palm centre to the point it aims at: the object's start centre, grasp_height_m up."""
        aim = np.asarray(start_m, dtype=float) + np.array([0.0, 0.0, self.p.grasp_height_m])
        return float(np.linalg.norm(world.truth.hand_position() - aim))

    def _score_hold(self, world, name: str, start_m) -> dict:
        """Lifted: the object is >= success_rise_m above its start for the whole hold, in contact
        with the hand (friction only: the world has no constraint to weld it)."""
        p = self.p
        rises, contact = [], []
        samples = max(1, int(math.ceil(p.hold_s / 0.1)))
        for _ in range(samples + 1):
            rises.append(float(world.truth.object_position(name)[2] - start_m[2]))
            contact.append(len(world.truth.touching(name)) > 0)
            self._step(world, int(round(0.1 / world.dt_s)))
        lifted = min(rises) >= p.success_rise_m and all(contact)
        return {"lifted": bool(lifted), "min_rise_m": min(rises)}

    def _score_palm_to_object(self, world, name: str) -> float:
        return float(np.linalg.norm(world.truth.hand_position() - world.truth.object_position(name)))

    def _score_mapped_object(self, world, colour: str) -> tuple[str, np.ndarray] | None:
        """The scene object of this colour nearest the robot (for near_space_map entries)."""
        best = None
        for name in world.experimenter.object_names():
            if world.experimenter.object_spec(name).colour != colour:
                continue
            pos = world.truth.object_position(name)
            if best is None or pos[0] < best[1][0]:
                best = (name, pos)
        return best
