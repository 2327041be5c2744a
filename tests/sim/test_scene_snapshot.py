"""The scene snapshot the log draws from: the frame tree composes to pybullet's link poses, the
robot's shapes are its URDF visuals, and objects show the colour they are painted now."""

from pathlib import Path

import numpy as np
import pytest

from devstages.sim import scene_snapshot as snap
from devstages.sim.scene_config import COLOURS, ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


@pytest.fixture(scope="module")
def world():
    scene = SceneConfig(table=True, image=ImageConfig(width_px=64, height_px=48), objects=(
        ObjectConfig(name="ball", shape="sphere", colour="red", size_m=0.05,
                     position_m=(0.3, -0.1, 0.0)),
        ObjectConfig(name="can", shape="cylinder", colour="blue", size_m=0.04, height_m=0.06,
                     position_m=(0.35, 0.1, 0.0)),
        ObjectConfig(name="parked", shape="box", colour="green", size_m=0.04, kinematic=True,
                     on_table=False, position_m=(0.0, -2.0, -5.0))))
    with World.open(scene, BALTAZAR, seed=0) as w:
        w.command_joints("arm", w.home()["arm"] + 0.3)
        w.step(120)
        yield w


def _compose(links):
    by_child = {link.child: link for link in links}
    assert len(by_child) == len(links), "a frame with two parents"

    def pose(name, depth=0):
        assert depth < 64, "a cycle in the frame tree"
        link = by_child[name]
        t = np.eye(4)
        t[:3, :3] = snap.matrix_from_quat(link.quat_xyzw)
        t[:3, 3] = link.position_m
        return t if link.parent == snap.WORLD_FRAME else pose(link.parent, depth + 1) @ t
    return {name: pose(name) for name in by_child}


def test_frame_tree_is_the_urdf_tree_and_composes_to_the_link_poses(world):
    links = snap.frame_tree(world)
    parents = {link.child: link.parent for link in links}
    assert parents["torso"] == "world" and parents["neck"] == "torso"
    assert parents["left_eye_optical"] == "left_eye"
    assert parents["ball"] == "world"
    composed = _compose(links)
    for name, (position, quat) in world.link_poses().items():
        assert np.allclose(composed[name][:3, 3], position, atol=1e-6), name
        assert np.allclose(composed[name][:3, :3], snap.matrix_from_quat(quat), atol=1e-6), name


def test_robot_shapes_are_the_urdf_visuals(world):
    shapes = snap.robot_shapes(world)
    assert {p.kind for prims in shapes.values() for p in prims} == {"box", "cylinder", "sphere"}
    torso = shapes["torso"]
    assert [p.kind for p in torso] == ["box", "cylinder"]
    assert np.allclose(torso[0].size_m, (0.14, 0.2, 0.3))
    assert np.allclose(torso[0].position_m, (0, 0, 0.69))
    assert np.allclose(torso[1].size_m, (0.1, 0.1, 0.54))  # diameter, diameter, length
    assert snap.camera_frames(world) == {"left": "left_eye_optical",
                                         "right": "right_eye_optical"}


def test_objects_in_their_current_colour_and_parked_ones_left_out(world):
    shapes = snap.object_shapes(world)
    assert set(shapes) == {"ball", "can"}
    (can,) = shapes["can"]
    assert can.kind == "cylinder" and np.allclose(can.size_m, (0.04, 0.04, 0.06))
    world.experimenter.recolour("ball", "yellow")
    try:
        (ball,) = snap.object_shapes(world)["ball"]
        assert np.allclose(np.array(ball.rgba[:3]) * 255, COLOURS["yellow"])
    finally:
        world.experimenter.restore_colour("ball")
    top, leg = snap.table_shapes(world)
    assert np.isclose(top.position_m[2] + top.size_m[2] / 2, world.table.top_z_m)


def test_the_batched_link_states_give_the_frame_tree_of_one_call_per_link(world):
    """frame_tree reads the moving links in one call: the frames of one getLinkState per link
    (the tree as first written), bit for bit, as the arm moves."""
    c = world._client

    def one_call_per_link():
        links = []
        for prefix, body, index, urdf in snap._bodies(world):
            parents = snap.urdf_parents(urdf)
            poses = {name: snap._link_world_frame(c, body, i) for name, i in index.items()}
            for name, (pos, orn) in poses.items():
                parent = parents.get(name)
                if parent in poses:
                    pos, orn = c.multiplyTransforms(*c.invertTransform(*poses[parent]), pos, orn)
                links.append((prefix + name, snap._rounded(pos), snap._rounded(orn)))
        return links

    rng = np.random.default_rng(0)
    for _ in range(5):
        for name, group in world.groups.items():
            world.command_joints(name, rng.uniform(group.lower_rad, group.upper_rad))
        world.step(10)
        robot = [(link.child, link.position_m, link.quat_xyzw)
                 for link in snap.frame_tree(world) if link.child not in world._objects]
        assert robot == one_call_per_link()
