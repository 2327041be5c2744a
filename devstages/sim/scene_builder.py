"""Static scenery and objects as pybullet bodies, from a SceneConfig (seeded placement)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.sim.scene_config import COLOURS, ObjectConfig, SceneConfig

# rolling resistance of a toy on the table (Bullet's torque per newton of normal force, in m):
# a 5 cm ball rolls with a coefficient of 0.02, a wooden toy on a wooden table
ROLLING_FRICTION_M = 0.0005
ROLLS = ("sphere", "cylinder")


def rgba(colour: str) -> list[float]:
    r, g, b = COLOURS[colour]
    return [r / 255.0, g / 255.0, b / 255.0, 1.0]


@dataclass(frozen=True)
class Table:
    top_z_m: float
    near_edge_x_m: float
    depth_m: float
    width_m: float

    @property
    def centre_xy_m(self) -> tuple[float, float]:
        return (self.near_edge_x_m + self.depth_m / 2.0, 0.0)

    def contains_xy(self, x: float, y: float) -> bool:
        return (self.near_edge_x_m <= x <= self.near_edge_x_m + self.depth_m
                and abs(y) <= self.width_m / 2.0)


class DrawnLast:
    """The floor's and the table's looks, made as visual-only bodies after every other body.

    TinyRenderer draws bodies in the order they were made and shades every pixel a surface wins
    at the time it is drawn: a floor made first was shaded under the whole table and a table
    under every object on it, then painted over (a fifth of a render's time). Drawn last, the
    hidden parts fail the depth test before shading; the images are the same pixel for pixel.
    The bodies that collide keep their ids and shapes, with a visual out of every view (a body
    without one is drawn from its collision shape)."""

    def __init__(self) -> None:
        self._pending: list[tuple[int, list, dict]] = []

    def add(self, order: int, position_m, **visual) -> None:
        self._pending.append((order, list(position_m), visual))

    def make(self, client) -> list[int]:
        """The visual-only bodies, in `order` (then as added); returns their ids."""
        bodies = []
        for _, position, visual in sorted(self._pending, key=lambda p: p[0]):
            body = client.createMultiBody(0, -1, client.createVisualShape(**visual), position)
            # no broadphase pairs with anything (pairs would change the solver's order)
            client.setCollisionFilterGroupMask(body, -1, 0, 0)
            bodies.append(body)
        self._pending = []
        return bodies


def unseen_visual(client) -> int:
    """A speck 100 m under the floor: the visual of a body whose looks are drawn last."""
    return client.createVisualShape(client.GEOM_BOX, halfExtents=[1e-4] * 3,
                                    visualFramePosition=[0.0, 0.0, -100.0])


def add_floor(client, drawn_last: DrawnLast) -> int:
    shape = client.createCollisionShape(client.GEOM_PLANE)
    body = client.createMultiBody(0, shape, unseen_visual(client), [0, 0, 0])
    client.changeDynamics(body, -1, lateralFriction=1.0)
    drawn_last.add(2, [0, 0, 0], shapeType=client.GEOM_BOX, halfExtents=[3, 3, 0.001],
                   rgbaColor=[0.85, 0.85, 0.82, 1])
    return body


def add_table(client, table: Table, drawn_last: DrawnLast) -> int:
    thickness = 0.04
    half = [table.depth_m / 2, table.width_m / 2, thickness / 2]
    shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
    cx, cy = table.centre_xy_m
    top = [cx, cy, table.top_z_m - thickness / 2]
    body = client.createMultiBody(0, shape, unseen_visual(client), top)
    drawn_last.add(0, top, shapeType=client.GEOM_BOX, halfExtents=half, rgbaColor=rgba("table"))
    # one central leg: enough to read as a table, cheap to render
    leg_h = max(table.top_z_m - thickness, 0.01)
    leg_shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=[0.04, 0.04, leg_h / 2])
    client.createMultiBody(0, leg_shape, unseen_visual(client), [cx, cy, leg_h / 2])
    drawn_last.add(1, [cx, cy, leg_h / 2], shapeType=client.GEOM_BOX,
                   halfExtents=[0.04, 0.04, leg_h / 2], rgbaColor=[0.35, 0.27, 0.2, 1])
    client.changeDynamics(body, -1, lateralFriction=1.0)
    return body


def object_half_height_m(spec: ObjectConfig) -> float:
    if spec.shape == "sphere":
        return spec.size_m / 2.0
    return (spec.height_m or spec.size_m) / 2.0


def check_object(spec: ObjectConfig) -> None:
    """Errors that name the object, before any body is made."""
    if spec.colour not in COLOURS:
        raise ValueError(f"object {spec.name!r}: unknown colour {spec.colour!r}; "
                         f"known: {sorted(COLOURS)}")
    if spec.shape not in ("sphere", "box", "cylinder"):
        raise ValueError(f"object {spec.name!r}: unknown shape {spec.shape!r}")
    if len(spec.position_m) not in (2, 3) or len(spec.randomize_m) not in (1, 2, 3):
        raise ValueError(f"object {spec.name!r}: position_m needs (x, y[, z]), randomize_m "
                         f"1-3 values")


def add_object(client, spec: ObjectConfig, position_m) -> int:
    h = spec.height_m or spec.size_m
    if spec.shape == "sphere":
        kw = dict(shapeType=client.GEOM_SPHERE, radius=spec.size_m / 2)
        shape = client.createCollisionShape(**kw)
        visual = client.createVisualShape(**kw, rgbaColor=rgba(spec.colour))
    elif spec.shape == "box":
        half = [spec.size_m / 2, spec.size_m / 2, h / 2]
        shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
        visual = client.createVisualShape(client.GEOM_BOX, halfExtents=half,
                                          rgbaColor=rgba(spec.colour))
    elif spec.shape == "cylinder":
        shape = client.createCollisionShape(client.GEOM_CYLINDER, radius=spec.size_m / 2, height=h)
        visual = client.createVisualShape(client.GEOM_CYLINDER, radius=spec.size_m / 2, length=h,
                                          rgbaColor=rgba(spec.colour))
    else:
        raise ValueError(f"object {spec.name!r}: unknown shape {spec.shape!r}")
    mass = 0.0 if spec.kinematic else spec.mass_kg
    body = client.createMultiBody(mass, shape, visual, list(position_m))
    # what can roll (the ball; a cylinder knocked onto its side) rolls against the same
    # resistance: without it a toppled cylinder rolled off the table and 8 m across the floor
    client.changeDynamics(body, -1, lateralFriction=spec.lateral_friction,
                          rollingFriction=ROLLING_FRICTION_M if spec.shape in ROLLS else 0.0,
                          spinningFriction=0.001)
    return body


def object_placement_m(spec: ObjectConfig, table: Table | None,
                       rng: np.random.Generator) -> np.ndarray:
    """Configured centre plus seeded uniform jitter; on_table objects rest on the table top."""
    pos = np.zeros(3)
    pos[:len(spec.position_m)] = spec.position_m
    jitter = np.resize(np.array(spec.randomize_m, dtype=float), 3)
    pos = pos + rng.uniform(-1.0, 1.0, 3) * jitter
    if spec.on_table:
        top = table.top_z_m if table is not None else 0.0
        pos[2] = top + object_half_height_m(spec) + 1e-4
    return pos


def resolve_table(scene: SceneConfig, robot_top_z_m: float, robot_edge_x_m: float) -> Table | None:
    if not scene.table:
        return None
    return Table(top_z_m=robot_top_z_m if scene.table_top_z_m is None else scene.table_top_z_m,
                 near_edge_x_m=(robot_edge_x_m if scene.table_near_edge_x_m is None
                                else scene.table_near_edge_x_m),
                 depth_m=scene.table_depth_m, width_m=scene.table_width_m)
