"""Every robot folder: URDF loads, its YAML names real joints/links, home is inside the limits,
random motion stays finite and above the floor, and the eyes see the head move."""

from pathlib import Path

import numpy as np
import pytest

from devstages.sim.robot_spec import load_robot_spec
from devstages.sim.scene_config import ImageConfig, SceneConfig
from devstages.sim.urdf_chain import parse_joints
from devstages.sim.world import World

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
ROBOT_DIRS = sorted(p.parent for p in ROBOTS_DIR.glob("*/robot.yaml"))
SMALL = SceneConfig(image=ImageConfig(width_px=64, height_px=48))


def test_the_three_robots_exist():
    assert {p.name for p in ROBOT_DIRS} >= {"baltazar", "hoap2_arm", "demonstrator"}


@pytest.fixture(scope="module", params=ROBOT_DIRS, ids=lambda p: p.name)
def world(request):
    w = World.open(SMALL, request.param, seed=0)
    yield w
    w.close()


@pytest.mark.parametrize("robot_dir", ROBOT_DIRS, ids=lambda p: p.name)
def test_yaml_names_exist_in_urdf(robot_dir):
    spec = load_robot_spec(robot_dir)
    joints = parse_joints(spec.urdf_path)
    joint_names = {j.name for j in joints.values()}
    links = set(joints) | {j.parent for j in joints.values()}
    for group in spec.groups.values():
        assert set(group.joints) <= joint_names, group.name
    for tip, link in spec.tips.items():
        assert link in links, tip
    for cam in spec.cameras.values():
        assert cam.link in links, cam.name
        assert cam.width_px > 0 and cam.height_px > 0 and 0 < cam.fov_y_deg < 170
    for link in spec.touch.values():
        assert link in links
    assert "hand" in spec.tips
    if spec.cameras:
        assert {"left", "right"} <= set(spec.cameras)
        assert {"left_eye", "right_eye"} <= set(spec.tips)
    assert (robot_dir / "README.md").is_file()


def test_home_within_limits(world):
    for name, group in world.groups.items():
        home = np.array(world.robot.home[name])
        assert np.all(home >= group.lower_rad) and np.all(home <= group.upper_rad), name
        assert np.allclose(world.read_joints(name), home, atol=1e-6), name


def test_random_targets_stay_finite_and_above_floor(world):
    rng = np.random.default_rng(1)
    for _ in range(4):  # a new target every 0.25 s, 1 s in all
        for name, group in world.groups.items():
            world.command_joints(name, rng.uniform(group.lower_rad, group.upper_rad))
        world.step(int(0.25 / world.dt_s))
    for name in world.groups:
        assert np.all(np.isfinite(world.read_joints(name)))
        assert np.all(np.isfinite(world.read_joint_velocities(name)))
    for link, (pos, quat) in world.link_poses().items():
        assert np.all(np.isfinite(pos)) and np.all(np.isfinite(quat)), link
        if not link.startswith("demonstrator/"):
            assert pos[2] > -0.01, link


def test_chain_matches_simulator(world):
    """The numpy chain built from the URDF puts every tip where pybullet does."""
    rng = np.random.default_rng(2)
    for name, group in world.groups.items():
        world.set_joints(name, rng.uniform(group.lower_rad, group.upper_rad))
    for tip in world.robot.tips:
        chain = world.chain(tip)
        q = world.chain_q(tip, world.joint_state())
        assert np.allclose(chain.position(q), world.truth.link_position(tip), atol=1e-5), tip


def test_eye_images_change_when_the_head_moves(world):
    if not world.eyes:
        pytest.skip("robot without cameras")
    for name in world.groups:
        world.set_joints(name, np.array(world.robot.home[name]))
    before = world.render_eyes()
    assert before["left"].shape == (48, 64, 3) and before["left"].dtype == np.uint8
    moving = [g for g in ("head", "eyes") if g in world.groups]
    if not moving:
        pytest.skip("fixed head")
    group = world.groups[moving[0]]
    q = np.array(world.robot.home[group.name])
    q[0] = np.clip(q[0] + 0.3, group.lower_rad[0], group.upper_rad[0])
    world.command_joints(group.name, q)
    world.step(120)
    after = world.render_eyes()
    for eye in ("left", "right"):
        changed = np.mean(np.any(before[eye] != after[eye], axis=2))
        assert changed > 0.1, eye
