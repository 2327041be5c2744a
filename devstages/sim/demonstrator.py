"""A scripted human demonstrator across the table: reach, pick, carry, place, rest.

Moves kinematically (it is part of the scene, not a learner): the hand follows minimum-jerk
(bell-shaped speed) paths with a slight upward bulge and pauses between steps; joint angles come
from closed-form inverse kinematics of a shoulder-yaw/pitch + elbow arm. A held object is carried
by resetting its pose to follow the hand; the demonstrator does not collide with anything.

Goal-directed reaching for the imitation games (`reach_for`): a reach can bow sideways, run at its
own speed, and switch goal mid-way. A switch is modelled as humans do it (Flash & Henis 1991): the
second movement, from the first goal to the new one, is superimposed on the unfinished first, so
the hand's velocity stays continuous. `wait_for_robot` makes the demonstrator wait for the robot's
turn: until the robot's arm has moved and then been still for a while (a person watching it).
`timeline` records when each movement started and ended and towards which goal: GROUND TRUTH,
for metrics only.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from devstages.sim.demo_script import GoalReach, WaitForRobot, _Segment, min_jerk  # noqa: F401
from devstages.sim.demonstrator_arm import DemonstratorArm
from devstages.sim.robot_spec import load_robot_spec
from devstages.sim.scene_builder import object_half_height_m
from devstages.sim.scene_config import DemoStepConfig, DemonstratorConfig

ROBOT_DIR = Path(__file__).resolve().parents[2] / "robots" / "demonstrator"
APPROACH_M = 0.08  # height above an object before descending onto it
LIFT_M = 0.10  # carrying height of an object's bottom above the table
GRASP_S = 0.25  # time to "close the hand" (a pause before the object moves)
SLEEVE_RGBA = (0.2, 0.3, 0.45, 1.0)  # the shirt's colour (URDF material "shirt")
AWAY_M = (60.0, 0.0, -5.0)  # where the demonstrator is while away (out of every view)
ARM_JOINTS = ("demo_shoulder_yaw", "demo_shoulder_pitch", "demo_elbow", "demo_wrist")  # ik's order


class Demonstrator:
    """Scripted arm; `play(script)` queues steps that `world.step` advances."""

    def __init__(self, world, config: DemonstratorConfig) -> None:
        self._world = world
        self.config = config
        c = world._client
        self._c = c
        spec = load_robot_spec(ROBOT_DIR)
        self._shoulder_m = np.array(config.shoulder_m, dtype=float)
        self._yaw_rad = math.pi  # facing -x (across the table); `seat` turns it
        self._rest_m = np.array(config.rest_hand_m, dtype=float)
        self._orn = c.getQuaternionFromEuler([0.0, 0.0, self._yaw_rad])
        self._body = c.loadURDF(str(spec.urdf_path), basePosition=self._shoulder_m.tolist(),
                                baseOrientation=self._orn, useFixedBase=True)
        self._joints = {}
        self._links = {c.getBodyInfo(self._body)[0].decode(): -1}
        for i in range(c.getNumJoints(self._body)):
            info = c.getJointInfo(self._body, i)
            self._joints[info[1].decode()] = i
            self._links[info[12].decode()] = i
            c.setJointMotorControl2(self._body, i, c.VELOCITY_CONTROL, force=0)
        for link in self._links.values():
            c.setCollisionFilterGroupMask(self._body, link, 0, 0)
        self._hand_link = self._links[spec.tips["hand"]]
        # long sleeves: below the face, the only skin a robot sees is the hand, so "the hand"
        # is one blob of skin colour (a bare forearm would pull its centroid 5-7 cm back)
        if "demo_forearm" in self._links:
            c.changeVisualShape(self._body, self._links["demo_forearm"], rgbaColor=SLEEVE_RGBA)
        self._arm = DemonstratorArm(self._shoulder_m)
        self._arm_joints = [self._joints[name] for name in ARM_JOINTS]
        self._posed_key, self._posed_q = None, None  # the hand last posed and its joint angles
        self._queue: list[_Segment] = []
        self._pending_steps: list = []  # DemoStepConfig | GoalReach | WaitForRobot
        self.timeline: list[dict] = []  # GROUND TRUTH (metrics only): movement starts and ends
        self._held: str | None = None
        self._held_offset_m = np.zeros(3)
        self._hand_m = self._rest_m.copy()
        self._apply_hand(self._hand_m)
        self._present = True

    def seat(self, turn_rad: float = 0.0, about_xy_m=None) -> None:
        """Seat the demonstrator turned by `turn_rad` about the vertical through `about_xy_m`
        (its configured seat, facing -x, turned around the table's task area): shoulder, resting
        hand and facing direction all turn together. 0: the configured seat. Nothing held."""
        about = np.zeros(2) if about_xy_m is None else np.asarray(about_xy_m, float)[:2]
        c, s = math.cos(turn_rad), math.sin(turn_rad)
        rot = np.array([[c, -s], [s, c]])

        def turned(p) -> np.ndarray:
            p = np.array(p, dtype=float)
            if turn_rad != 0.0:  # 0: the configured seat exactly
                p[:2] = about + rot @ (p[:2] - about)
            return p
        self.stop()
        self._held = None
        self._shoulder_m = turned(self.config.shoulder_m)
        self._rest_m = turned(self.config.rest_hand_m)
        self._yaw_rad = math.pi + float(turn_rad)
        self._orn = self._c.getQuaternionFromEuler([0.0, 0.0, self._yaw_rad])
        self._arm = DemonstratorArm(self._shoulder_m, yaw_rad=self._yaw_rad)
        self._posed_key = None
        self._hand_m = self._rest_m.copy()
        if self._present:
            self._c.resetBasePositionAndOrientation(self._body, self._shoulder_m.tolist(),
                                                    self._orn)
            self._apply_hand(self._hand_m)

    @property
    def shoulder_m(self) -> np.ndarray:
        """Where the demonstrator's shoulder is now (its seat)."""
        return self._shoulder_m.copy()

    @property
    def rest_hand_m(self) -> np.ndarray:
        """Where its hand rests now (its seat)."""
        return self._rest_m.copy()

    def facing_yaw_rad(self) -> float:
        """Ground truth (exposed through world.truth.demonstrator_yaw_rad): which way it faces."""
        return self._yaw_rad

    # ---- public ------------------------------------------------------------------------------
    @property
    def present(self) -> bool:
        """Seated at the table. The demonstrator comes when it has something to show (a script
        is played) and is away otherwise, so it is in nobody's view during the stages that do
        not imitate (far vergence targets would otherwise hide in its body)."""
        return self._present

    def enter(self) -> None:
        if not self._present:
            self._c.resetBasePositionAndOrientation(self._body, self._shoulder_m.tolist(),
                                                    self._orn)
            self._present = True
            self._apply_hand(self._hand_m)

    def leave(self) -> None:
        if self._present:
            self._c.resetBasePositionAndOrientation(self._body, list(AWAY_M), self._orn)
            self._present = False
    @property
    def busy(self) -> bool:
        return bool(self._queue or self._pending_steps)

    @property
    def holding(self) -> str | None:
        return self._held

    def play(self, script) -> None:
        """Queue steps (DemoStepConfig or mappings with the same fields, GoalReach, WaitForRobot)
        after current ones. A demonstrator away comes to the table."""
        script = list(script)
        if script:
            self.enter()
        for step in script:
            if isinstance(step, (GoalReach, WaitForRobot)):
                self._pending_steps.append(step)
                continue
            if isinstance(step, dict):
                step = DemoStepConfig(**{k: (tuple(v) if isinstance(v, list) else v)
                                         for k, v in step.items()})
            self._pending_steps.append(step)

    def reach_for(self, obj: str, **options) -> None:
        """Queue a goal-directed reach (fields of GoalReach), then the usual pause."""
        self.play([GoalReach(obj, **options)])

    def wait_for_robot(self, **options) -> None:
        """Queue a wait for the robot's turn (fields of WaitForRobot)."""
        self.play([WaitForRobot(**options)])

    @property
    def waiting_for_robot(self) -> bool:
        return bool(self._queue) and self._queue[0].kind == "wait_robot"

    def stop(self) -> None:
        self._queue.clear()
        self._pending_steps.clear()

    def reset(self) -> None:
        """Rest posture, nothing held, then the configured script (if any) queued."""
        self.stop()
        self.timeline = []
        self._held = None
        self._hand_m = self._rest_m.copy()
        self._apply_hand(self._hand_m)
        if self.config.script:
            self.play(self.config.script)
        else:
            self.leave()  # back when a script is played

    def hand_position(self) -> np.ndarray:
        """Ground truth (exposed through world.truth.demonstrator_hand_position)."""
        s = self._c.getLinkState(self._body, self._hand_link, computeForwardKinematics=True)
        return np.array(s[4])

    def random_script(self, rng: np.random.Generator, n_moves: int = 2,
                      objects: tuple[str, ...] | None = None) -> tuple[DemoStepConfig, ...]:
        """A task: pick n random objects in turn and place each at a free random spot."""
        w = self._world
        names = list(objects or [n for n in w.experimenter.object_names()
                                 if not w.experimenter.object_spec(n).kinematic])
        table = w.table
        x_lo = table.near_edge_x_m + 0.25 if table else 0.3
        x_hi = (table.near_edge_x_m + table.depth_m - 0.1) if table else 0.6
        x_hi = max(min(x_hi, self._shoulder_m[0] - 0.25), x_lo + 0.05)
        taken = [w.truth.object_position(n)[:2] for n in names]
        steps = []
        for _ in range(n_moves):
            name = names[int(rng.integers(len(names)))]
            for _attempt in range(50):
                xy = np.array([rng.uniform(x_lo, x_hi), rng.uniform(-0.25, 0.25)])
                if all(np.linalg.norm(xy - t) > 0.09 for t in taken):
                    break
            taken.append(xy)
            steps += [DemoStepConfig(action="pick", object=name),
                      DemoStepConfig(action="place", position_m=(float(xy[0]), float(xy[1])))]
        steps.append(DemoStepConfig(action="rest"))
        return tuple(steps)

    def can_reach(self, hand_m, margin_m: float = 0.01) -> bool:
        """Whether the hand can be put at `hand_m` (the arm's two links reach it with margin)."""
        return self._arm.can_reach(hand_m, margin_m)

    def link_poses(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        out = {}
        for name, idx in self._links.items():
            if idx < 0:
                pos, orn = self._c.getBasePositionAndOrientation(self._body)
            else:
                s = self._c.getLinkState(self._body, idx, computeForwardKinematics=True)
                pos, orn = s[4], s[5]
            out[f"demonstrator/{name}"] = (np.array(pos), np.array(orn))
        return out

    # ---- stepping ----------------------------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        if not self._present:
            return  # away and idle (play() seats it first): enter() re-poses the arm
        while not self._queue and self._pending_steps:
            self._queue.extend(self._expand(self._pending_steps.pop(0)))
        if not self._queue:
            self._apply_hand(self._hand_m)  # hold still against gravity
            self._follow()
            return
        seg = self._queue[0]
        if seg.kind == "attach":
            self._held = seg.object
            self._held_offset_m = self._world.truth.object_position(seg.object) - self._hand_m
            self._queue.pop(0)
        elif seg.kind == "detach":
            self._release()
            self._queue.pop(0)
        elif seg.kind == "pause":
            seg.elapsed_s += dt_s
            if seg.elapsed_s >= seg.duration_s:
                self._queue.pop(0)
        elif seg.kind == "wait_robot":
            if self._robot_turn_over(seg, dt_s):
                self._queue.pop(0)
        else:  # move
            if seg.start_m is None:
                seg.start_m = self._hand_m.copy()
                self._mark("move_start", seg.goal)
            seg.elapsed_s += dt_s
            self._hand_m = self._path_point(seg, seg.elapsed_s)
            if seg.second_end_m is not None and seg.elapsed_s >= seg.switch_s > \
                    seg.elapsed_s - dt_s:
                self._mark("switch", seg.second_goal)
            if seg.elapsed_s >= seg.duration_s:
                self._queue.pop(0)
                self._mark("move_end", seg.second_goal or seg.goal)
        self._apply_hand(self._hand_m)
        self._follow()

    def _path_point(self, seg: _Segment, t_s: float) -> np.ndarray:
        """Minimum-jerk from start to end with an upward and a sideways bulge; a goal switch adds
        a second minimum-jerk movement (first end -> second end) from `switch_s` on."""
        s = min_jerk(t_s / (seg.first_duration_s or seg.duration_s))
        delta = seg.end_m - seg.start_m
        length = float(np.linalg.norm(delta))
        point = seg.start_m + s * delta
        point[2] += self.config.curvature * length * math.sin(math.pi * s)
        if seg.lateral and length > 1e-9:
            side = np.array([-delta[1], delta[0], 0.0])
            if np.linalg.norm(side) > 1e-9:
                point += seg.lateral * length * math.sin(math.pi * s) * side / np.linalg.norm(side)
        if seg.second_end_m is not None and t_s > seg.switch_s:
            s2 = min_jerk((t_s - seg.switch_s) / seg.second_duration_s)
            delta2 = seg.second_end_m - seg.end_m
            point = point + s2 * delta2
            point[2] += self.config.curvature * float(np.linalg.norm(delta2)) * \
                math.sin(math.pi * s2)
        return point

    def _robot_turn_over(self, seg: _Segment, dt_s: float) -> bool:
        """A person watching the robot: its arm moved, then stayed still for `still_s`."""
        wait = seg.wait
        seg.elapsed_s += dt_s
        speeds = [np.abs(self._world._true_joints(g)[1]) for g in wait.groups
                  if g in self._world.groups]
        moving = any(float(v.max(initial=0.0)) > wait.speed_rad_s for v in speeds)
        seg.seen_moving |= moving
        seg.still_s = 0.0 if moving or not seg.seen_moving else seg.still_s + dt_s
        if seg.elapsed_s >= wait.timeout_s:
            self._mark("wait_timeout", "")
            return True
        return seg.still_s >= wait.still_s

    def _mark(self, event: str, goal: str) -> None:
        self.timeline.append({"t_s": float(self._world.time_s), "event": event, "goal": goal,
                              "hand_m": self._hand_m.tolist()})

    def _follow(self) -> None:
        if self._held is None:
            return
        w = self._world
        body = w._objects[self._held]
        self._c.resetBasePositionAndOrientation(body, (self._hand_m + self._held_offset_m).tolist(),
                                                self._c.getBasePositionAndOrientation(body)[1])
        self._c.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])

    def _release(self) -> None:
        self._held = None

    # ---- script expansion --------------------------------------------------------------------
    def _duration(self, start_m, end_m, step: DemoStepConfig) -> float:
        if step.duration_s > 0:
            return step.duration_s
        distance = float(np.linalg.norm(np.asarray(end_m) - np.asarray(start_m)))
        # min-jerk peak speed is 1.875 D / T
        return max(0.4, 1.875 * distance / self.config.peak_speed_m_s)

    def _move(self, start_m, end_m, step) -> _Segment:
        end_m = np.asarray(end_m, dtype=float)
        return _Segment("move", self._duration(start_m, end_m, step), end_m=end_m)

    def _goal_reach(self, here: np.ndarray, step: GoalReach) -> _Segment:
        w = self._world
        end = w.truth.object_position(step.object) + [0.0, 0.0, APPROACH_M]
        speed = step.peak_speed_m_s or self.config.peak_speed_m_s
        first = step.duration_s or max(0.4, 1.875 * float(np.linalg.norm(end - here)) / speed)
        seg = _Segment("move", first, end_m=end, lateral=step.lateral_curvature,
                       goal=step.object, first_duration_s=first)
        if step.switch_to:
            second_end = w.truth.object_position(step.switch_to) + [0.0, 0.0, APPROACH_M]
            second = step.second_duration_s or max(
                0.4, 1.875 * float(np.linalg.norm(second_end - end)) / speed)
            seg.second_end_m, seg.second_goal = second_end, step.switch_to
            seg.switch_s = min(max(step.switch_at_frac, 0.0), 1.0) * first
            seg.second_duration_s = second
            seg.duration_s = max(first, seg.switch_s + second)
        return seg

    def _table_z(self) -> float:
        t = self._world.table
        return t.top_z_m if t is not None else 0.0

    def _expand(self, step: DemoStepConfig) -> list[_Segment]:
        """Turn one scripted step into moves/pauses, reading object positions now."""
        w = self._world
        here = self._hand_m.copy()
        pause = _Segment("pause", self.config.pause_s)
        if isinstance(step, WaitForRobot):
            return [_Segment("wait_robot", wait=step), _Segment("pause", step.reaction_s)]
        if isinstance(step, GoalReach):
            return [self._goal_reach(here, step), pause]
        if step.action == "pause":
            return [_Segment("pause", step.duration_s or self.config.pause_s)]
        if step.action == "rest":
            return [self._move(here, self._rest_m, step), pause]
        if step.action == "reach":
            if step.object:
                target = w.truth.object_position(step.object) + [0.0, 0.0, APPROACH_M]
            else:
                target = self._point(step.position_m, default_z=self._table_z() + APPROACH_M)
            return [self._move(here, target, step), pause]
        if step.action == "pick":
            obj = w.truth.object_position(step.object)
            above = obj + [0.0, 0.0, APPROACH_M]
            lift = obj.copy()
            lift[2] = self._table_z() + LIFT_M + object_half_height_m(
                w.experimenter.object_spec(step.object))
            return [self._move(here, above, step), self._move(above, obj, step),
                    _Segment("pause", GRASP_S), _Segment("attach", object=step.object),
                    self._move(obj, lift, step), pause]
        if step.action in ("carry", "place"):
            if self._held is None and not any(s.kind == "attach" for s in self._queue):
                return [pause]  # nothing in hand: a no-op rather than an error mid-run
            half = object_half_height_m(w.experimenter.object_spec(self._held)) if self._held \
                else 0.02
            offset = self._held_offset_m
            if step.action == "carry":
                goal_obj = self._point(step.position_m,
                                       default_z=self._table_z() + LIFT_M + half)
                return [self._move(here, goal_obj - offset, step), pause]
            down_obj = self._point(step.position_m, default_z=self._table_z() + half + 1e-3)
            down_obj[2] = self._table_z() + half + 1e-3
            above_obj = down_obj + [0.0, 0.0, APPROACH_M]
            return [self._move(here, above_obj - offset, step),
                    self._move(above_obj - offset, down_obj - offset, step),
                    _Segment("pause", GRASP_S), _Segment("detach"),
                    self._move(down_obj - offset, down_obj - offset + [0, 0, APPROACH_M], step),
                    pause]
        raise ValueError(f"unknown demonstrator action {step.action!r}")

    @staticmethod
    def _point(position_m, default_z: float) -> np.ndarray:
        p = [float(v) for v in position_m]
        if len(p) == 2:
            p.append(default_z)
        if len(p) != 3:
            raise ValueError(f"demonstrator step needs (x, y) or (x, y, z), got {position_m}")
        return np.array(p)

    # ---- inverse kinematics ------------------------------------------------------------------
    def _apply_hand(self, hand_m: np.ndarray) -> None:
        """Joint angles set directly, and motors told to hold them through the next step (in one
        batched call: with the IK kept, a third of the per-joint calls' cost)."""
        key = np.asarray(hand_m, dtype=float).tobytes()
        if key != self._posed_key:  # the closed-form IK of an unchanged hand is unchanged
            self._posed_key = key
            self._posed_q = [float(q) for q in self._arm.ik(hand_m)]
        q = self._posed_q
        for index, v in zip(self._arm_joints, q):
            # one call per joint: resetJointStatesMultiDof changed level-3 trajectories at
            # rounding level (quick.yaml imitate_reach), this does not
            self._c.resetJointState(self._body, index, v, 0.0)
        self._c.setJointMotorControlArray(self._body, self._arm_joints, self._c.POSITION_CONTROL,
                                          targetPositions=q, forces=[500.0] * len(q))
