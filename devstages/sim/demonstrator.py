"""A scripted human demonstrator across the table: reach, pick, carry, place, rest.

Moves kinematically (it is part of the scene, not a learner): the hand follows minimum-jerk
(bell-shaped speed) paths with a slight upward bulge and pauses between steps; joint angles come
from closed-form inverse kinematics of a shoulder-yaw/pitch + elbow arm. A held object is carried
by resetting its pose to follow the hand; the demonstrator does not collide with anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devstages.sim.robot_spec import load_robot_spec
from devstages.sim.scene_builder import object_half_height_m
from devstages.sim.scene_config import DemoStepConfig, DemonstratorConfig

ROBOT_DIR = Path(__file__).resolve().parents[2] / "robots" / "demonstrator"
APPROACH_M = 0.08  # height above an object before descending onto it
LIFT_M = 0.10  # carrying height of an object's bottom above the table
GRASP_S = 0.25  # time to "close the hand" (a pause before the object moves)
HAND_PITCH_RAD = 2.0  # hand direction from hanging: pointing forward and down
HAND_CENTRE_OFFSET_M = (0.03, -0.08)  # wrist -> hand centre in the hand frame (URDF)


def min_jerk(tau: float) -> float:
    """Flash & Hogan position profile on [0, 1]: zero speed and acceleration at both ends."""
    t = min(max(tau, 0.0), 1.0)
    return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


@dataclass
class _Segment:
    kind: str  # move | pause | attach | detach
    duration_s: float = 0.0
    end_m: np.ndarray | None = None
    start_m: np.ndarray | None = None
    object: str = ""
    elapsed_s: float = 0.0


class Demonstrator:
    """Scripted arm; `play(script)` queues steps that `world.step` advances."""

    def __init__(self, world, config: DemonstratorConfig) -> None:
        self._world = world
        self.config = config
        c = world._client
        self._c = c
        spec = load_robot_spec(ROBOT_DIR)
        self._shoulder_m = np.array(config.shoulder_m, dtype=float)
        # facing -x: yaw by pi about z
        self._orn = c.getQuaternionFromEuler([0.0, 0.0, math.pi])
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
        self._upper_m = 0.28
        self._fore_m = 0.25  # elbow to wrist (URDF)
        self._queue: list[_Segment] = []
        self._pending_steps: list[DemoStepConfig] = []
        self._held: str | None = None
        self._held_offset_m = np.zeros(3)
        self._hand_m = np.array(config.rest_hand_m, dtype=float)
        self._apply_hand(self._hand_m)

    # ---- public ------------------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return bool(self._queue or self._pending_steps)

    @property
    def holding(self) -> str | None:
        return self._held

    def play(self, script) -> None:
        """Queue steps (DemoStepConfig or mappings with the same fields) after current ones."""
        for step in script:
            if isinstance(step, dict):
                step = DemoStepConfig(**{k: (tuple(v) if isinstance(v, list) else v)
                                         for k, v in step.items()})
            self._pending_steps.append(step)

    def stop(self) -> None:
        self._queue.clear()
        self._pending_steps.clear()

    def reset(self) -> None:
        """Rest posture, nothing held, then the configured script (if any) queued."""
        self.stop()
        self._held = None
        self._hand_m = np.array(self.config.rest_hand_m, dtype=float)
        self._apply_hand(self._hand_m)
        if self.config.script:
            self.play(self.config.script)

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
        else:  # move
            if seg.start_m is None:
                seg.start_m = self._hand_m.copy()
            seg.elapsed_s += dt_s
            s = min_jerk(seg.elapsed_s / seg.duration_s)
            delta = seg.end_m - seg.start_m
            bulge = self.config.curvature * np.linalg.norm(delta) * math.sin(math.pi * s)
            self._hand_m = seg.start_m + s * delta + np.array([0.0, 0.0, bulge])
            if seg.elapsed_s >= seg.duration_s:
                self._queue.pop(0)
        self._apply_hand(self._hand_m)
        self._follow()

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

    def _table_z(self) -> float:
        t = self._world.table
        return t.top_z_m if t is not None else 0.0

    def _expand(self, step: DemoStepConfig) -> list[_Segment]:
        """Turn one scripted step into moves/pauses, reading object positions now."""
        w = self._world
        here = self._hand_m.copy()
        pause = _Segment("pause", self.config.pause_s)
        if step.action == "pause":
            return [_Segment("pause", step.duration_s or self.config.pause_s)]
        if step.action == "rest":
            return [self._move(here, self.config.rest_hand_m, step), pause]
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
        """Joint angles set directly, and motors told to hold them through the next step."""
        for name, q in zip(("demo_shoulder_yaw", "demo_shoulder_pitch", "demo_elbow",
                            "demo_wrist"), self._ik(hand_m)):
            index = self._joints[name]
            self._c.resetJointState(self._body, index, float(q), 0.0)
            self._c.setJointMotorControl2(self._body, index, self._c.POSITION_CONTROL,
                                          targetPosition=float(q), force=500.0)

    def _ik(self, hand_m: np.ndarray) -> tuple[float, float, float, float]:
        """Closed form: yaw towards the target, hand held at a fixed pitch (forward-down), the
        wrist placed behind the hand centre, then a planar two-link pitch/elbow (elbow below)."""
        d_world = np.asarray(hand_m, dtype=float) - self._shoulder_m
        d = np.array([-d_world[0], -d_world[1], d_world[2]])  # into the facing -x frame
        yaw = math.atan2(d[1], d[0]) if abs(d[0]) + abs(d[1]) > 1e-9 else 0.0
        c, s = math.cos(HAND_PITCH_RAD), math.sin(HAND_PITCH_RAD)
        hx, hz = HAND_CENTRE_OFFSET_M
        r = math.hypot(d[0], d[1]) - (c * hx - s * hz)
        z = d[2] - (s * hx + c * hz)
        l1, l2 = self._upper_m, self._fore_m
        reach = min(max(math.hypot(r, z), abs(l1 - l2) + 1e-6), l1 + l2 - 1e-6)
        cos_inner = (l1 * l1 + l2 * l2 - reach * reach) / (2 * l1 * l2)
        elbow = math.pi - math.acos(min(max(cos_inner, -1.0), 1.0))
        phi = math.atan2(r, -z)  # angle of the wrist from hanging straight down
        pitch = phi - math.atan2(l2 * math.sin(elbow), l1 + l2 * math.cos(elbow))
        wrist = HAND_PITCH_RAD - pitch - elbow
        return yaw, pitch, elbow, wrist
