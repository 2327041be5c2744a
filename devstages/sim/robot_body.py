"""The robot's body in the physics client: loading its URDF (self-collision on, grasping
friction) and its named joint groups, each driven by a speed-limited position servo."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.kinematics import clip
from devstages.sim.robot_spec import RobotSpec


@dataclass(frozen=True)
class JointGroup:
    name: str
    joint_names: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    max_velocity_rad_s: np.ndarray


@dataclass
class Motor:
    """Speed-limited position servo: the setpoint walks to the target at max velocity."""

    indices: list[int]
    target: np.ndarray
    setpoint: np.ndarray
    max_velocity: np.ndarray
    max_force: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    settled: bool = False  # setpoint at target and already sent: nothing to resend
    _step: tuple = (None, None)  # (dt_s, max_velocity * dt_s), computed once per dt

    def _step_rad(self, dt_s: float) -> np.ndarray:
        if self._step[0] != dt_s:
            self._step = (dt_s, self.max_velocity * dt_s)
        return self._step[1]

    def advance(self, client, body: int, dt_s: float) -> None:
        """One physics step of the setpoint's walk to the target, sent as a position command."""
        if self.settled:
            return  # pybullet keeps the last motor command
        step = self._step_rad(dt_s)
        delta = clip(self.target - self.setpoint, -step, step)
        self.setpoint = self.setpoint + delta
        client.setJointMotorControlArray(
            body, self.indices, client.POSITION_CONTROL,
            targetPositions=self.setpoint.tolist(),
            targetVelocities=(delta / dt_s).tolist(),
            forces=self.max_force.tolist(),
            positionGains=[0.3] * len(self.indices),
            velocityGains=[1.0] * len(self.indices))
        self.settled = not delta.any()


def load_robot_body(c, robot: RobotSpec) -> tuple[int, dict[str, int], dict[str, int]]:
    """The robot's URDF in the client: (body id, joint index by name, link index by name)."""
    # self-collision on: the arm cannot pass through the torso or the head. Links joined by a
    # joint are excluded (they touch at the joint by construction); robots/make_urdfs.py keeps
    # every other pair apart at home and over the hand's travel
    body = c.loadURDF(str(robot.urdf_path), basePosition=list(robot.base_position_m),
                      useFixedBase=True,
                      flags=(c.URDF_USE_INERTIA_FROM_FILE | c.URDF_USE_SELF_COLLISION
                             | c.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT))
    joint_index: dict[str, int] = {}
    link_index: dict[str, int] = {}
    base_name = c.getBodyInfo(body)[0].decode()
    link_index[base_name] = -1
    for i in range(c.getNumJoints(body)):
        info = c.getJointInfo(body, i)
        joint_index[info[1].decode()] = i
        link_index[info[12].decode()] = i
        # friction for grasping (FACTS.md recipe); disable pybullet's default velocity motors
        c.changeDynamics(body, i, lateralFriction=1.0)
        if info[2] != c.JOINT_FIXED:
            c.setJointMotorControl2(body, i, c.VELOCITY_CONTROL, force=0)
    return body, joint_index, link_index


def joint_groups(c, body: int, robot: RobotSpec, joint_index: dict[str, int]
                 ) -> tuple[dict[str, JointGroup], dict[str, Motor]]:
    """The named joint groups robot.yaml declares, with their limits and servos (at home)."""
    groups: dict[str, JointGroup] = {}
    motors: dict[str, Motor] = {}
    for name, g in robot.groups.items():
        missing = [j for j in g.joints if j not in joint_index]
        if missing:
            raise ValueError(f"{robot.name}: group {name!r} names unknown joints {missing}")
        idx = [joint_index[j] for j in g.joints]
        lower = np.array([c.getJointInfo(body, i)[8] for i in idx])
        upper = np.array([c.getJointInfo(body, i)[9] for i in idx])
        vmax = np.array(g.max_velocity_rad_s)
        groups[name] = JointGroup(name, g.joints, lower, upper, vmax)
        home = np.array(robot.home[name], dtype=float)
        motors[name] = Motor(idx, home.copy(), home.copy(), vmax, np.array(g.max_force),
                             lower, upper)
    return groups, motors
