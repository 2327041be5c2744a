"""The simulated world: the only door to pybullet (contract: docs/ARCHITECTURE.md).

Stages see numpy arrays and names; body ids stay in here. Each World owns its own
BulletClient (sim/client.py), so several worlds can coexist in one process.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from devstages.sim.quiet import c_output_silenced

with c_output_silenced():
    import pybullet

from devstages.kinematics import KinematicChain
from devstages.perception.camera import Intrinsics
from devstages.sim import rendering
from devstages.sim.client import CachedClient
from devstages.sim.demonstrator import Demonstrator
from devstages.sim.experimenter import Experimenter
from devstages.sim.model_error import erred_intrinsics, erred_joints, model_error_rng
from devstages.sim.robot_body import Motor, joint_groups, load_robot_body
from devstages.sim.robot_spec import RobotSpec, load_robot_spec
from devstages.sim.scene_builder import (DrawnLast, Table, add_floor, add_object, add_table,
                                         check_object, object_placement_m, resolve_table)
from devstages.sim.scene_config import SceneConfig
from devstages.sim.truth import Truth
from devstages.sim.urdf_chain import build_chain, parse_joints


@dataclass
class _StateCallback:
    callback: Callable[[int], None]
    period_ns: int
    next_ns: int


class World:
    """One scene: robot, table, objects, optional demonstrator, fixed-step physics."""

    def __init__(self, scene: SceneConfig, robot: RobotSpec, seed: int, gui: bool) -> None:
        self.scene = scene
        self.robot = robot
        self._gui = gui
        with c_output_silenced():
            self._client = CachedClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        # what the run paid for, kept across reset() and never moved by continue_clock(): the
        # bench's per-stage floor (pairs x the cost of a pair + steps x the cost of a step)
        self._physics_steps_simulated = 0
        self._stereo_pairs_rendered = 0
        try:
            self._run_seed = int(seed)
            self._build(scene, robot, seed, gui)
        except BaseException:
            self.close()
            raise

    def _build(self, scene: SceneConfig, robot: RobotSpec, seed: int, gui: bool,
               stage_seed: int | None = None) -> None:
        """The simulation from scratch; `seed` is the run's (the erred self-model), `stage_seed`
        (default: `seed`) the noise streams' and the objects' placement jitter. The bodies are
        made in a fixed order (it decides draw order and ids): floor, table, robot, objects,
        demonstrator, then the visual-only looks."""
        c = self._client
        self._reset_physics(scene, gui)
        drawn_last = DrawnLast()  # the floor's and the table's looks (see DrawnLast)
        self._floor = add_floor(c, drawn_last)
        self.table: Table | None = resolve_table(scene, robot.table_top_z_m,
                                                 robot.table_near_edge_x_m)
        self._table = add_table(c, self.table, drawn_last) if self.table is not None else None
        self._load_robot(robot)
        self._set_cameras(scene, robot)
        self._set_self_model(scene, seed)
        self._add_objects(scene)
        self._callbacks: list[_StateCallback] = []
        self._attach_parts(scene)
        drawn_last.make(c)
        self._seed_rngs(seed if stage_seed is None else stage_seed)
        self._place_all()

    def _reset_physics(self, scene: SceneConfig, gui: bool) -> None:
        c = self._client
        self._hz = float(scene.physics_hz)
        self.dt_s = 1.0 / self._hz
        self._steps = 0
        c.resetSimulation()
        c.setTimeStep(self.dt_s)
        c.setGravity(0, 0, -scene.gravity_m_s2)
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSolverIterations=20)
        if gui:
            c.configureDebugVisualizer(c.COV_ENABLE_GUI, 0)

    def _load_robot(self, robot: RobotSpec) -> None:
        c = self._client
        self._body, self._joint_index, self._link_index = load_robot_body(c, robot)
        self._urdf_joints = parse_joints(robot.urdf_path)
        base_pose = np.eye(4)
        base_pose[:3, 3] = robot.base_position_m
        self._base_pose = base_pose
        self._chains: dict[str, KinematicChain] = {}  # the robot's own (possibly erred) model
        self._true_chains: dict[str, KinematicChain] = {}  # the simulated body (truth only)
        self.groups, self._motors = joint_groups(c, self._body, robot, self._joint_index)

    def _set_cameras(self, scene: SceneConfig, robot: RobotSpec) -> None:
        """Each eye's true intrinsics: the robot's camera unless `scene.image` overrides."""
        self._intrinsics: dict[str, Intrinsics] = {}
        for eye, cam in robot.cameras.items():
            o = scene.image
            w = (o.width_px if o and o.width_px else cam.width_px)
            h = (o.height_px if o and o.height_px else cam.height_px)
            fov = (o.fov_y_deg if o and o.fov_y_deg else cam.fov_y_deg)
            self._intrinsics[eye] = Intrinsics.from_vertical_fov(int(w), int(h), float(fov))
        self._projection = {eye: rendering.projection_matrix(i, self._client)
                            for eye, i in self._intrinsics.items()}

    def _set_self_model(self, scene: SceneConfig, seed: int) -> None:
        """The robot's own joints and intrinsics: the true ones, or drawn erred once from the
        run's seed (scene.model_error)."""
        self._model_joints = self._urdf_joints
        self._model_intrinsics = dict(self._intrinsics)
        if scene.model_error is not None:
            rng = model_error_rng(scene.model_error, seed)
            self._model_joints = erred_joints(self._urdf_joints, scene.model_error, rng)
            self._model_intrinsics = {eye: erred_intrinsics(i, scene.model_error, rng)
                                      for eye, i in self._intrinsics.items()}

    def _add_objects(self, scene: SceneConfig) -> None:
        self._objects: dict[str, int] = {}
        self._object_specs = {o.name: o for o in scene.objects}
        if len(self._object_specs) != len(scene.objects):
            raise ValueError("scene objects need unique names")
        for spec in scene.objects:
            check_object(spec)
            self._objects[spec.name] = add_object(self._client, spec, (0.0, 0.0, -10.0))
        self._hidden: set[str] = set()
        self._painted: dict[str, str] = {}  # objects recoloured for a trial (experimenter)

    def _attach_parts(self, scene: SceneConfig) -> None:
        """The experimenter, the truth and the demonstrator. On a rebuild (reset) the same
        objects on the new simulation: whoever holds world.demonstrator, world.truth or
        world.experimenter holds a live one."""
        parts = getattr(self, "_parts", None)
        if parts is None:
            self.experimenter, self.truth = Experimenter(self), Truth(self)
            self.demonstrator = None
            if scene.demonstrator is not None:
                self.demonstrator = Demonstrator(self, scene.demonstrator)
            self._parts = (self.experimenter, self.truth, self.demonstrator)
        else:
            for part in parts[:2]:
                part.__init__(self)
            if parts[2] is not None:
                parts[2].__init__(self, scene.demonstrator)

    # ---- lifecycle ---------------------------------------------------------------------------
    @classmethod
    def open(cls, scene: SceneConfig, robot_dir: Path, seed: int, gui: bool = False) -> "World":
        return cls(scene, load_robot_spec(Path(robot_dir)), int(seed), gui)

    def close(self) -> None:
        if self._client is not None:
            self._client.disconnect()
            self._client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _seed_rngs(self, seed: int) -> None:
        self._placement_rng = np.random.default_rng([seed, 0])
        self._encoder_rng = np.random.default_rng([seed, 1])
        self._pixel_rng = np.random.default_rng([seed, 2])

    def _place_all(self) -> None:
        for name, motor in self._motors.items():
            self.set_joints(name, np.array(self.robot.home[name]))
        for spec in self.scene.objects:
            self.experimenter.place(spec.name, object_placement_m(spec, self.table,
                                                                  self._placement_rng))
        if self.demonstrator is not None:
            self.demonstrator.reset()

    def reset(self, seed: int) -> None:
        """A fresh simulation of the same scene: robot at home, objects re-placed (seeded
        jitter), objects in their configured colours, the noise streams drawn from `seed`; the
        clock and the state callbacks carry on. Rebuilt, not teleported back: Bullet keeps
        state a teleport does not clear (contact caches, sleeping bodies), so a stage after a
        reset would depend on what ran before it, and a resumed stage would not repeat the one
        of the run from scratch."""
        steps, callbacks = self._steps, self._callbacks
        self._build(self.scene, self.robot, self._run_seed, self._gui, stage_seed=int(seed))
        self._steps, self._callbacks = steps, callbacks

    @property
    def physics_steps_simulated(self) -> int:
        """stepSimulation calls since the world opened (resets included; not the clock)."""
        return self._physics_steps_simulated

    @property
    def stereo_pairs_rendered(self) -> int:
        """render_eyes() calls since the world opened: each is one image per eye."""
        return self._stereo_pairs_rendered

    @property
    def steps_done(self) -> int:
        """Physics steps since the world opened (the clock, in steps)."""
        return self._steps

    def continue_clock(self, steps_done: int) -> None:
        """Set the clock to where an earlier run's world stopped (resume: the stages after it
        then start at the time they started at in the run from scratch, and the logs follow on
        in time). Only forward, only before any step."""
        if self._steps != 0 or steps_done < 0:
            raise ValueError("the clock can only be set forward on a world that has not stepped")
        self._steps = int(steps_done)
        for cb in self._callbacks:
            cb.next_ns = self.time_ns

    # ---- time --------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self._steps / self._hz

    @property
    def time_ns(self) -> int:
        """Exact integer nanoseconds (floor) for an integral physics rate."""
        if float(self._hz).is_integer():
            return self._steps * 1_000_000_000 // int(self._hz)
        return int(self._steps * 1e9 / self._hz)

    def step(self, n: int = 1) -> None:
        """n fixed physics steps; the speed-limited servos and the demonstrator advance too."""
        c = self._client
        for _ in range(int(n)):
            for motor in self._motors.values():
                motor.advance(c, self._body, self.dt_s)
            if self.demonstrator is not None:
                self.demonstrator.advance(self.dt_s)
            c.stepSimulation()
            self._steps += 1
            self._physics_steps_simulated += 1
            if self._callbacks:
                now = self.time_ns
                for cb in self._callbacks:
                    if now >= cb.next_ns:
                        cb.next_ns = now + cb.period_ns
                        cb.callback(now)

    def on_state(self, callback: Callable[[int], None], every_s: float) -> None:
        """Call `callback(time_ns)` from inside step() at most every `every_s` of sim time."""
        period = max(int(round(every_s * 1e9)), 1)
        self._callbacks.append(_StateCallback(callback, period, self.time_ns))

    # ---- joints ------------------------------------------------------------------------------
    def _group(self, group: str) -> Motor:
        try:
            return self._motors[group]
        except KeyError:
            raise KeyError(f"robot {self.robot.name!r} has no joint group {group!r}; "
                           f"groups: {sorted(self._motors)}") from None

    def _true_joints(self, group: str) -> tuple[np.ndarray, np.ndarray]:
        states = self._client.getJointStates(self._body, self._group(group).indices)
        return (np.array([s[0] for s in states], dtype=float),
                np.array([s[1] for s in states], dtype=float))

    def read_joints(self, group: str) -> np.ndarray:
        q, _ = self._true_joints(group)
        if self.scene.encoder_noise_rad > 0:
            q = q + self._encoder_rng.normal(0.0, self.scene.encoder_noise_rad, q.shape)
        return q

    def read_joint_velocities(self, group: str) -> np.ndarray:
        return self._true_joints(group)[1]

    def command_joints(self, group: str, target) -> None:
        """Position target (clipped to the limits), reached at the group's speed limit."""
        motor = self._group(group)
        target = np.asarray(target, dtype=float).reshape(-1)
        if target.shape != motor.target.shape:
            raise ValueError(f"group {group!r} has {motor.target.size} joints, got {target.size}")
        if not np.all(np.isfinite(target)):
            # a stage bug (e.g. a prediction from an empty map) must not reach the physics
            raise ValueError(f"group {group!r}: non-finite joint target {target.tolist()}")
        motor.target = np.clip(target, motor.lower, motor.upper)
        motor.settled = False

    def commanded_joints(self, group: str) -> np.ndarray:
        return self._group(group).target.copy()

    def set_joints(self, group: str, q) -> None:
        """Teleport (experimenter only: trial set-up, never a learning shortcut)."""
        motor = self._group(group)
        q = np.clip(np.asarray(q, dtype=float).reshape(-1), motor.lower, motor.upper)
        if q.shape != motor.target.shape:
            raise ValueError(f"group {group!r} has {motor.target.size} joints, got {q.size}")
        for i, qi in zip(motor.indices, q):
            self._client.resetJointState(self._body, i, float(qi), 0.0)
        motor.target = q.copy()
        motor.setpoint = q.copy()
        motor.settled = False

    def joint_state(self) -> dict[str, np.ndarray]:
        """True joint positions by group (for the log; no encoder noise)."""
        return {name: self._true_joints(name)[0] for name in self._motors}

    def home(self) -> dict[str, np.ndarray]:
        return {name: np.array(q) for name, q in self.robot.home.items()}

    # ---- touch -------------------------------------------------------------------------------
    def touch(self) -> dict[str, float]:
        """Normal force (N) on each touch link from anything but the robot itself."""
        out = {}
        for name, link in self.robot.touch.items():
            idx = self._link_index[link]
            contacts = self._client.getContactPoints(bodyA=self._body, linkIndexA=idx)
            out[name] = float(sum(cp[9] for cp in contacts if cp[2] != self._body))
        return out

    # ---- cameras and kinematics --------------------------------------------------------------
    def camera_intrinsics(self, eye: str) -> Intrinsics:
        """The robot's own (believed) intrinsics: erred under scene.model_error. Images are
        rendered with the true ones (`world.truth.camera_intrinsics`)."""
        return self._model_intrinsics[eye]

    @property
    def eyes(self) -> tuple[str, ...]:
        return tuple(self._intrinsics)

    def _link_pose(self, link: str) -> np.ndarray:
        idx = self._link_index[link]
        c = self._client
        if idx < 0:
            pos, orn = c.getBasePositionAndOrientation(self._body)
        else:
            state = c.getLinkState(self._body, idx, computeForwardKinematics=True)
            pos, orn = state[4], state[5]
        return rendering.pose_matrix(pos, orn, c)

    def _true_eye_pose(self, eye: str) -> np.ndarray:
        return self._link_pose(self.robot.cameras[eye].link)

    def render_eyes(self) -> dict[str, np.ndarray]:
        """{eye: (H, W, 3) uint8} from each eye's true link pose (pixel noise if configured)."""
        self._stereo_pairs_rendered += 1
        return {eye: self._render_eye(eye) for eye in self._intrinsics}

    def _render_eye(self, eye: str) -> np.ndarray:
        intr = self._intrinsics[eye]
        # scoring that needs the body ids of what the eyes saw (truth.demonstrator_occlusion)
        # asks for them once; they then come from the same render, for the state it showed
        want_ids = self.truth.wants_eye_segmentation
        image, ids = rendering.render_with_segmentation(
            self._client, rendering.view_matrix(self._true_eye_pose(eye)), self._projection[eye],
            intr.width_px, intr.height_px, segmentation=want_ids)
        if want_ids:
            self.truth.remember_eye_segmentation(eye, ids)
        return rendering.add_pixel_noise(image, self.scene.pixel_noise_std, self._pixel_rng)

    def render_overview(self) -> np.ndarray:
        cam = self.scene.overview_camera
        c = self._client
        view = c.computeViewMatrix(list(cam.eye_m), list(cam.target_m), [0, 0, 1])
        proj = c.computeProjectionMatrixFOV(cam.fov_y_deg, cam.width_px / cam.height_px, 0.02, 10)
        return rendering.render(c, list(view), list(proj), cam.width_px, cam.height_px)

    def chain(self, tip: str) -> KinematicChain:
        """Numpy chain from the torso to a named tip (robot.yaml `tips`) or any URDF link, as
        the robot models itself (erred under scene.model_error; the body itself is not)."""
        if tip not in self._chains:
            self._chains[tip] = build_chain(self._model_joints, self._tip_link(tip),
                                            self._base_pose)
        return self._chains[tip]

    def _true_chain(self, tip: str) -> KinematicChain:
        """The simulated body's chain (for world.truth and tests)."""
        if tip not in self._true_chains:
            self._true_chains[tip] = build_chain(self._urdf_joints, self._tip_link(tip),
                                                 self._base_pose)
        return self._true_chains[tip]

    def _tip_link(self, tip: str) -> str:
        link = self.robot.tips.get(tip, tip)
        if link not in self._link_index:
            raise KeyError(f"robot {self.robot.name!r} has no tip or link {tip!r}; "
                           f"tips: {sorted(self.robot.tips)}")
        return link

    def _joint_value_map(self, joint_state: dict[str, np.ndarray] | None) -> dict[str, float]:
        state = joint_state if joint_state is not None else {
            g: self.read_joints(g) for g in self._motors}
        values = {}
        for group, q in state.items():
            for name, qi in zip(self.groups[group].joint_names, np.asarray(q, dtype=float)):
                values[name] = float(qi)
        return values

    def chain_q(self, tip: str, joint_state: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """The chain's joint values picked from a joint state by group (default: read now)."""
        values = self._joint_value_map(joint_state)
        return np.array([values[j] for j in self.chain(tip).joint_names])

    def eye_poses(self, joint_state: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """4x4 world <- camera (OpenCV) per eye, from the robot's own chains (erred under
        scene.model_error) and the given or read joints."""
        values = self._joint_value_map(joint_state)
        out = {}
        for eye in self._intrinsics:
            chain = self.chain(f"{eye}_eye")
            out[eye] = chain.pose(np.array([values[j] for j in chain.joint_names]))
        return out

    # ---- visualisation -----------------------------------------------------------------------
    def link_poses(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Robot links and scene objects: name -> (position (3,), quaternion xyzw (4,))."""
        c = self._client
        out = {}
        for link, idx in self._link_index.items():
            if idx < 0:
                pos, orn = c.getBasePositionAndOrientation(self._body)
            else:
                s = c.getLinkState(self._body, idx, computeForwardKinematics=True)
                pos, orn = s[4], s[5]
            out[link] = (np.array(pos), np.array(orn))
        for name, body in self._objects.items():
            pos, orn = c.getBasePositionAndOrientation(body)
            out[name] = (np.array(pos), np.array(orn))
        if self.demonstrator is not None:
            out.update(self.demonstrator.link_poses())
        return out
