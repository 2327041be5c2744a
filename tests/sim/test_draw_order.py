"""The floor and the table drawn last (scene_builder.DrawnLast) give the eye images of the scene
drawn in the order it was made, pixel for pixel, and the same body ids on every pixel that shows
a robot link, an object or the demonstrator."""

from pathlib import Path

import numpy as np

from devstages.config.loader import load_config
from devstages.sim import rendering, scene_builder, world as world_module
from devstages.sim.world import World

ROOT = Path(__file__).resolve().parents[2]


def _first_add_floor(client, drawn_last):
    """The floor as it was made before: its looks on the colliding body, drawn first."""
    shape = client.createCollisionShape(client.GEOM_PLANE)
    visual = client.createVisualShape(client.GEOM_BOX, halfExtents=[3, 3, 0.001],
                                      rgbaColor=[0.85, 0.85, 0.82, 1])
    body = client.createMultiBody(0, shape, visual, [0, 0, 0])
    client.changeDynamics(body, -1, lateralFriction=1.0)
    return body


def _first_add_table(client, table, drawn_last):
    thickness = 0.04
    half = [table.depth_m / 2, table.width_m / 2, thickness / 2]
    shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
    visual = client.createVisualShape(client.GEOM_BOX, halfExtents=half,
                                      rgbaColor=scene_builder.rgba("table"))
    cx, cy = table.centre_xy_m
    body = client.createMultiBody(0, shape, visual, [cx, cy, table.top_z_m - thickness / 2])
    leg_h = max(table.top_z_m - thickness, 0.01)
    leg_shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=[0.04, 0.04, leg_h / 2])
    leg_vis = client.createVisualShape(client.GEOM_BOX, halfExtents=[0.04, 0.04, leg_h / 2],
                                       rgbaColor=[0.35, 0.27, 0.2, 1])
    client.createMultiBody(0, leg_shape, leg_vis, [cx, cy, leg_h / 2])
    client.changeDynamics(body, -1, lateralFriction=1.0)
    return body


def _views(world, rng, n):
    out = []
    for k in range(n):
        for group in ("head", "eyes"):
            lo, hi = world.groups[group].lower_rad, world.groups[group].upper_rad
            world.set_joints(group, rng.uniform(np.maximum(lo, -1.0), np.minimum(hi, 1.0)))
        (world.demonstrator.enter if k % 2 else world.demonstrator.leave)()
        world.set_joints("arm", rng.uniform(world.groups["arm"].lower_rad,
                                            world.groups["arm"].upper_rad))
        for eye in world.eyes:
            intr = world._intrinsics[eye]
            out.append(rendering.render_with_segmentation(
                world._client, rendering.view_matrix(world._true_eye_pose(eye)),
                world._projection[eye], intr.width_px, intr.height_px))
    return out


def test_the_floor_and_table_drawn_last_change_no_pixel(monkeypatch):
    scene = load_config(ROOT / "configs" / "pathway.yaml").scene
    robot = ROOT / "robots" / "baltazar"
    with World.open(scene, robot, seed=0) as world:
        new = _views(world, np.random.default_rng(5), 12)
        shown = {world._body, *world._objects.values(), world.demonstrator._body}
    monkeypatch.setattr(world_module, "add_floor", _first_add_floor)
    monkeypatch.setattr(world_module, "add_table", _first_add_table)
    monkeypatch.setattr(scene_builder.DrawnLast, "make", lambda self, client: [])
    with World.open(scene, robot, seed=0) as world:
        old = _views(world, np.random.default_rng(5), 12)
    for (rgb_new, ids_new), (rgb_old, ids_old) in zip(new, old):
        assert np.array_equal(rgb_new, rgb_old)
        body_new, body_old = ids_new & ((1 << 24) - 1), ids_old & ((1 << 24) - 1)
        on_shown = np.isin(body_old, list(shown)) & (ids_old >= 0)
        assert np.array_equal(ids_new[on_shown], ids_old[on_shown])
        assert np.array_equal(np.isin(body_new, list(shown)) & (ids_new >= 0), on_shown)
