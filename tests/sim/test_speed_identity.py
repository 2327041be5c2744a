"""The world's speed-ups change no number: the demonstrator posed in batched calls moves the scene
exactly as one call per joint did, and the cached client calls the same pybullet functions."""

from pathlib import Path

import numpy as np
import pybullet

from devstages.sim.scene_config import (DemonstratorConfig, DemoStepConfig, ImageConfig,
                                        ObjectConfig, SceneConfig)
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
SCENE = SceneConfig(
    image=ImageConfig(width_px=64, height_px=48),
    objects=(ObjectConfig(name="red_ball", position_m=(0.45, 0.10, 0.0)),
             ObjectConfig(name="blue_block", shape="box", colour="blue",
                          position_m=(0.30, -0.15, 0.0))),
    demonstrator=DemonstratorConfig(script=(DemoStepConfig(action="pick", object="red_ball"),
                                            DemoStepConfig(action="place",
                                                           position_m=(0.5, 0.2)))))


def _per_joint_apply_hand(demo):
    """The demonstrator's pose as it was set before the batching: one call per joint."""
    def apply(hand_m):
        for name, q in zip(("demo_shoulder_yaw", "demo_shoulder_pitch", "demo_elbow",
                            "demo_wrist"), demo._arm.ik(hand_m)):
            index = demo._joints[name]
            demo._c.resetJointState(demo._body, index, float(q), 0.0)
            demo._c.setJointMotorControl2(demo._body, index, demo._c.POSITION_CONTROL,
                                          targetPosition=float(q), force=500.0)
    return apply


def _trace(world, steps: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    out = []
    for k in range(steps):
        if k % 60 == 0:  # the arm sweeps through the block now and then
            world.command_joints("arm", [rng.uniform(0.3, 1.2), 0.3, rng.uniform(-0.6, 0.3),
                                         rng.uniform(0.3, 1.6), 0.0, rng.uniform(-0.5, 0.5)])
        world.step(1)
        poses = world.demonstrator.link_poses()
        out.append(np.concatenate([world.joint_state()["arm"],
                                   world.truth.object_position("red_ball"),
                                   world.truth.object_position("blue_block")]
                                  + [p for pose in poses.values() for p in pose]))
    return np.array(out)


def test_the_batched_demonstrator_pose_moves_the_scene_bit_for_bit_as_before():
    with World.open(SCENE, BALTAZAR, seed=0) as new, World.open(SCENE, BALTAZAR, seed=0) as old:
        old.demonstrator._apply_hand = _per_joint_apply_hand(old.demonstrator)
        old.demonstrator._apply_hand(old.demonstrator._hand_m)
        for world in (new, old):  # seated again: what the eyes see before the next step too
            world.demonstrator.leave()
            world.demonstrator._hand_m = np.array([0.6, 0.05, 0.75])
            world.demonstrator.enter()
        for eye in new.eyes:
            assert np.array_equal(new.render_eyes()[eye], old.render_eyes()[eye])
        a, b = _trace(new, 900), _trace(old, 900)  # the pick, the carry and the still hand
        assert np.ptp(a[:, 6:9], axis=0).max() > 0.05  # the ball was carried
        assert np.array_equal(a, b)


def test_the_cached_client_calls_the_same_functions():
    with World.open(SceneConfig(image=ImageConfig(width_px=64, height_px=48)), BALTAZAR,
                    seed=0) as world:
        c = world._client
        first = c.getBasePositionAndOrientation
        assert c.getBasePositionAndOrientation is first  # kept, not rebuilt per call
        assert first.func is pybullet.getBasePositionAndOrientation
        assert first.keywords == {"physicsClientId": c._client}
        assert "disconnect" not in c.__dict__


class _Recorder:
    POSITION_CONTROL = 2

    def __init__(self) -> None:
        self.sent = []

    def setJointMotorControlArray(self, body, indices, mode, **kw):
        self.sent.append(kw)


def test_the_motor_walk_sends_what_np_clip_would_have():
    from devstages.sim.robot_body import Motor
    rng = np.random.default_rng(0)
    vmax = np.array([1.5, 1.5, 1.5, 1.5, 2.0, 2.0])
    motor = Motor([0, 1, 2, 3, 4, 5], np.zeros(6), np.zeros(6), vmax, np.full(6, 20.0),
                  -np.ones(6) * 3, np.ones(6) * 3)
    client, setpoint, dt = _Recorder(), np.zeros(6), 1.0 / 240.0
    for k in range(400):
        if k % 40 == 0:
            motor.target, motor.settled = rng.uniform(-1, 1, 6), False
        want = np.clip(motor.target - setpoint, -vmax * dt, vmax * dt)  # the walk as it was
        motor.advance(client, 0, dt)
        if not want.any():
            continue
        setpoint = setpoint + want
        assert client.sent[-1]["targetPositions"] == setpoint.tolist()
        assert client.sent[-1]["targetVelocities"] == (want / dt).tolist()
