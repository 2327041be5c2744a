"""World API: servos with speed limits, determinism, reset, experimenter, truth, callbacks."""

from pathlib import Path

import numpy as np
import pytest

from devstages.sim.scene_config import ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
SMALL = SceneConfig(image=ImageConfig(width_px=64, height_px=48))


def test_default_scene_is_a_table_scene_for_baltazar():
    with World.open(SceneConfig(), ROBOTS / "baltazar", seed=0) as world:
        assert set(world.groups) == {"head", "eyes", "arm", "hand"}
        assert world.table is not None
        world.step(240)
        for name in world.experimenter.object_names():
            pos = world.truth.object_position(name)
            assert world.table.contains_xy(pos[0], pos[1]), name
            assert pos[2] > world.table.top_z_m, name  # resting on the table, not fallen


def test_speed_limit_and_tracking():
    with World.open(SMALL, ROBOTS / "hoap2_arm", seed=0) as world:
        q0 = world.read_joints("arm")
        target = q0 + np.array([0.6, 0.0, 0.0, -0.6])
        world.command_joints("arm", target)
        world.step(48)  # 0.2 s at 1.5 rad/s: at most 0.3 rad
        moved = np.abs(world.read_joints("arm") - q0)
        assert moved[0] < 0.3 + 0.02 and moved[0] > 0.2
        world.step(240)
        assert np.allclose(world.read_joints("arm"), target, atol=0.01)
        assert world.time_s == pytest.approx(288 / 240)
        assert world.time_ns == 288 * 10**9 // 240


def test_commands_are_clipped_to_limits():
    with World.open(SMALL, ROBOTS / "hoap2_arm", seed=0) as world:
        world.command_joints("arm", [10.0, 10.0, 10.0, 10.0])
        np.testing.assert_allclose(world.commanded_joints("arm"), world.groups["arm"].upper_rad)
        with pytest.raises(KeyError, match="no joint group"):
            world.read_joints("eyes")


def _trajectory(seed):
    scene = SceneConfig(image=ImageConfig(width_px=64, height_px=48),
                        objects=(ObjectConfig(name="ball", randomize_m=(0.03, 0.03, 0.0)),),
                        encoder_noise_rad=0.001, pixel_noise_std=2.0)
    with World.open(scene, ROBOTS / "baltazar", seed=seed) as world:
        rng = np.random.default_rng(0)
        states = []
        for _ in range(5):
            world.command_joints("arm", rng.uniform(world.groups["arm"].lower_rad,
                                                    world.groups["arm"].upper_rad))
            world.step(30)
            states.append(np.concatenate([world.read_joints(g) for g in world.groups]
                                         + [world.truth.object_position("ball")]))
        return np.array(states), world.render_eyes()["left"]


def test_same_seed_bit_identical_other_seed_differs():
    a, img_a = _trajectory(5)
    b, img_b = _trajectory(5)
    c, _ = _trajectory(6)
    assert np.array_equal(a, b) and np.array_equal(img_a, img_b)
    assert not np.array_equal(a, c)


def test_reset_homes_robot_replaces_objects_keeps_clock():
    scene = SceneConfig(objects=(ObjectConfig(name="ball", position_m=(0.3, 0.0, 0.0),
                                              randomize_m=(0.05, 0.05, 0.0)),))
    with World.open(scene, ROBOTS / "baltazar", seed=1) as world:
        first = world.truth.object_position("ball")
        world.command_joints("arm", world.groups["arm"].lower_rad)
        world.experimenter.place("ball", (0.5, 0.3, 0.9))
        world.step(100)
        world.reset(seed=1)
        assert world.time_s == pytest.approx(100 / 240)
        assert np.allclose(world.read_joints("arm"), world.robot.home["arm"], atol=1e-9)
        assert np.allclose(world.truth.object_position("ball"), first)
        world.reset(seed=2)
        assert not np.allclose(world.truth.object_position("ball"), first)
        assert abs(world.truth.object_position("ball")[0] - 0.3) <= 0.05


def test_experimenter_place_hide_and_kinematic_target():
    scene = SceneConfig(objects=(
        ObjectConfig(name="target", colour="yellow", on_table=False, kinematic=True,
                     position_m=(0.4, 0.0, 0.95)),
        ObjectConfig(name="block", shape="box", colour="green")))
    with World.open(scene, ROBOTS / "baltazar", seed=0) as world:
        assert world.experimenter.object_names() == ("target", "block")
        assert world.experimenter.object_spec("block").shape == "box"
        world.step(240)
        assert np.allclose(world.truth.object_position("target"), (0.4, 0.0, 0.95))  # floats
        world.experimenter.hide("block")
        world.step(60)
        assert world.truth.object_position("block")[2] < -1.0
        for eye in ("left", "right"):
            assert world.truth.project(eye, world.truth.object_position("block")) is None
        world.experimenter.place("block", world.experimenter.resting_position_m("block", .3, 0))
        world.step(120)
        pos = world.truth.object_position("block")
        assert pos[2] == pytest.approx(world.table.top_z_m + 0.02, abs=2e-3)  # dynamic again
        with pytest.raises(KeyError):
            world.experimenter.place("nothing", (0, 0, 1))


def test_truth_projection_of_vergence_target_and_eye_poses():
    scene = SceneConfig(objects=(ObjectConfig(name="t", on_table=False, kinematic=True,
                                              position_m=(0.5, 0.0, 0.95)),))
    with World.open(scene, ROBOTS / "baltazar", seed=0) as world:
        world.set_joints("head", [0.0, 0.0])
        world.set_joints("eyes", [0.0, 0.0, 0.0])
        poses = world.eye_poses()
        assert set(poses) == {"left", "right"}
        # optical axes point forward (+x), image right is -y, baseline 68 mm
        assert np.allclose(poses["left"][:3, 2], (1, 0, 0), atol=1e-6)
        assert np.allclose(poses["left"][:3, 0], (0, -1, 0), atol=1e-6)
        assert np.linalg.norm(poses["left"][:3, 3] - poses["right"][:3, 3]) == \
            pytest.approx(0.068)
        assert np.allclose(poses["left"], world.truth.eye_pose("left"), atol=1e-6)
        # a point straight ahead of the eyes' midpoint: left eye sees it right of centre
        mid = (poses["left"][:3, 3] + poses["right"][:3, 3]) / 2
        world.experimenter.place("t", mid + [0.4, 0, 0])
        u_left, _ = world.truth.project("left", mid + [0.4, 0, 0])
        u_right, _ = world.truth.project("right", mid + [0.4, 0, 0])
        assert u_left > 64 > u_right
        # joint_state given explicitly: chain kinematics without reading the simulator
        moved = world.eye_poses({"head": np.array([0.3, 0.0]), "eyes": np.zeros(3)})
        assert not np.allclose(moved["left"], poses["left"])


def test_on_state_called_from_step_at_period():
    with World.open(SMALL, ROBOTS / "hoap2_arm", seed=0) as world:
        times = []
        world.on_state(times.append, every_s=0.1)
        world.step(240)
        assert len(times) == 10
        assert np.allclose(np.diff(times), 0.1e9, atol=5e6)
        assert times[-1] <= world.time_ns


def test_joint_state_and_link_poses_for_the_recorder():
    with World.open(SMALL, ROBOTS / "baltazar", seed=0) as world:
        state = world.joint_state()
        assert set(state) == {"head", "eyes", "arm", "hand"} and state["arm"].shape == (6,)
        poses = world.link_poses()
        assert "hand_marker" in poses and "red_ball" in poses
        pos, quat = poses["hand_marker"]
        assert np.allclose(pos, world.truth.hand_marker_position())
        assert quat.shape == (4,) and np.linalg.norm(quat) == pytest.approx(1.0)


def test_several_worlds_coexist():
    with World.open(SMALL, ROBOTS / "hoap2_arm", seed=0) as a, \
            World.open(SMALL, ROBOTS / "baltazar", seed=0) as b:
        a.command_joints("arm", a.groups["arm"].upper_rad * 0.5)
        a.step(60)
        b.step(60)
        assert np.allclose(b.read_joints("arm"), b.robot.home["arm"], atol=1e-3)
        assert not np.allclose(a.read_joints("arm"), a.robot.home["arm"], atol=1e-2)


def test_noise_options():
    noisy = SceneConfig(objects=(), image=ImageConfig(width_px=64, height_px=48),
                        encoder_noise_rad=0.01, pixel_noise_std=3.0)
    with World.open(noisy, ROBOTS / "baltazar", seed=0) as world:
        reads = np.array([world.read_joints("arm") for _ in range(200)])
        assert np.std(reads - world.joint_state()["arm"]) == pytest.approx(0.01, rel=0.15)
        a, b = world.render_eyes()["left"], world.render_eyes()["left"]
        assert np.std(a.astype(float) - b.astype(float)) == pytest.approx(3.0 * 2**0.5, rel=0.2)
    with World.open(SMALL, ROBOTS / "baltazar", seed=0) as world:
        a, b = world.render_eyes()["left"], world.render_eyes()["left"]
        assert np.array_equal(a, b)
        assert np.array_equal(world.read_joints("arm"), world.joint_state()["arm"])


def test_bad_object_is_named():
    scene = SceneConfig(objects=(ObjectConfig(name="odd", colour="chartreuse"),))
    with pytest.raises(ValueError, match="odd.*chartreuse"):
        World.open(scene, ROBOTS / "hoap2_arm", seed=0)
