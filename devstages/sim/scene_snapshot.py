"""What the world looks like, as plain numpy/dicts for the log's 3-D scene (foxglove.SceneUpdate).

The recorder draws the robot, the demonstrator, the table and the objects from this, and writes
the frame tree (parent links from the URDFs, objects under `world`) as foxglove.FrameTransforms.
Shapes hang on frames: each primitive is given in the frame of its link or object, so the 3-D
viewer moves it with the transform tree and the scene itself needs re-sending only at a low rate.
Robot shapes come from the URDF's visual elements (read from the XML, like urdf_chain, so link
frames are exactly pybullet's), objects from the scene config and their current paint.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from devstages.sim.scene_config import COLOURS
from devstages.sim.urdf_chain import rpy_matrix

WORLD_FRAME = "world"
HIDDEN_BELOW_Z_M = -1.0  # objects parked under the floor are not in the scene
# the tree is for viewing: 0.1 um and 1e-7 in a quaternion are far below what a viewer shows,
# and rounding off the float noise of composing poses lets a fixed joint's transform repeat
# byte for byte, so the log's compression removes it
TF_DECIMALS = 7


@dataclass(frozen=True)
class Primitive:
    """One visual shape in its frame. size_m: box extents; sphere diameter (x3); cylinder
    (diameter, diameter, length along its z)."""

    kind: str  # box | sphere | cylinder
    size_m: tuple[float, float, float]
    position_m: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class FrameLink:
    """One edge of the frame tree: child's pose in its parent's frame."""

    parent: str
    child: str
    position_m: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]


# ---- quaternions (x, y, z, w) ------------------------------------------------------------------
def quat_from_matrix(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix."""
    m = np.asarray(r, dtype=float)
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def matrix_from_quat(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _pose(position, quat) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = matrix_from_quat(quat)
    t[:3, 3] = position
    return t


# ---- URDF visuals and tree ---------------------------------------------------------------------
def _floats(text: str | None, default) -> list[float]:
    return [float(v) for v in text.split()] if text else list(default)


@lru_cache(maxsize=8)
def urdf_visuals(urdf_path: Path) -> dict[str, tuple[Primitive, ...]]:
    """link name -> its visual primitives (meshes are skipped: our robots have none)."""
    root = ET.parse(urdf_path).getroot()
    materials = {}
    for m in root.findall("material"):
        colour = m.find("color")
        if colour is not None:
            materials[m.get("name")] = tuple(_floats(colour.get("rgba"), (0.7, 0.7, 0.7, 1)))
    out: dict[str, tuple[Primitive, ...]] = {}
    for link in root.findall("link"):
        shapes = []
        for visual in link.findall("visual"):
            origin = visual.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
            rpy = _floats(origin.get("rpy") if origin is not None else None, (0, 0, 0))
            rgba = (0.7, 0.7, 0.7, 1.0)
            material = visual.find("material")
            if material is not None:
                colour = material.find("color")
                if colour is not None:
                    rgba = tuple(_floats(colour.get("rgba"), rgba))
                else:
                    rgba = materials.get(material.get("name"), rgba)
            geometry = visual.find("geometry")
            shape = _geometry(geometry) if geometry is not None else None
            if shape is None:
                continue
            kind, size = shape
            shapes.append(Primitive(kind, size, tuple(xyz),
                                    tuple(quat_from_matrix(rpy_matrix(rpy))), rgba))
        out[link.get("name")] = tuple(shapes)
    return out


def _geometry(geometry) -> tuple[str, tuple[float, float, float]] | None:
    box, sphere, cyl = geometry.find("box"), geometry.find("sphere"), geometry.find("cylinder")
    if box is not None:
        return "box", tuple(_floats(box.get("size"), (0.1, 0.1, 0.1)))
    if sphere is not None:
        d = 2 * float(sphere.get("radius"))
        return "sphere", (d, d, d)
    if cyl is not None:
        d = 2 * float(cyl.get("radius"))
        return "cylinder", (d, d, float(cyl.get("length")))
    return None


@lru_cache(maxsize=8)
def urdf_parents(urdf_path: Path) -> dict[str, str]:
    """child link -> parent link, from the URDF's joints."""
    root = ET.parse(urdf_path).getroot()
    return {j.find("child").get("link"): j.find("parent").get("link")
            for j in root.findall("joint")}


# ---- the world's bodies ------------------------------------------------------------------------
def _bodies(world) -> list[tuple[str, int, dict[str, int], Path]]:
    """(frame prefix, body id, link name -> index, URDF) for the robot and the demonstrator."""
    out = [("", world._body, world._link_index, Path(world.robot.urdf_path))]
    demo = world.demonstrator
    if demo is not None:
        out.append(("demonstrator/", demo._body, demo._links, _demonstrator_urdf()))
    return out


@lru_cache(maxsize=1)
def _demonstrator_urdf() -> Path:
    from devstages.sim.demonstrator import ROBOT_DIR
    from devstages.sim.robot_spec import load_robot_spec

    return Path(load_robot_spec(ROBOT_DIR).urdf_path)


def visible_objects(world) -> list[str]:
    c = world._client
    return [name for name, body in world._objects.items()
            if name not in world._hidden
            and c.getBasePositionAndOrientation(body)[0][2] > HIDDEN_BELOW_Z_M]


def frame_tree(world) -> list[FrameLink]:
    """Every frame with its parent: robot and demonstrator links as in their URDFs (roots under
    `world`), scene objects under `world`."""
    c = world._client
    links = []
    for prefix, body, index, urdf in _bodies(world):
        parents = urdf_parents(urdf)
        poses = _link_world_frames(c, body, index)
        inverted = {}  # a parent's inverse, once for all its children
        for name, (pos, orn) in poses.items():
            parent = parents.get(name)
            if parent in poses:
                inverse = inverted.get(parent)
                if inverse is None:
                    inverse = inverted[parent] = c.invertTransform(*poses[parent])
                pos, orn = c.multiplyTransforms(*inverse, pos, orn)
                parent_frame = prefix + parent
            else:
                parent_frame = WORLD_FRAME
            links.append(FrameLink(parent_frame, prefix + name, _rounded(pos), _rounded(orn)))
    for name, body in world._objects.items():
        pos, orn = c.getBasePositionAndOrientation(body)
        links.append(FrameLink(WORLD_FRAME, name, _rounded(pos), _rounded(orn)))
    return links


def _rounded(values) -> tuple[float, ...]:
    return tuple([round(float(v), TF_DECIMALS) + 0.0 for v in values])  # + 0.0: no "-0.0"


def _link_world_frames(client, body: int, index: dict[str, int]) -> dict[str, tuple]:
    """Link name -> `_link_world_frame`, in `index`'s order: the moving links' states in one
    call (one forward pass of the body instead of one per link, the same numbers)."""
    moving = [i for i in index.values() if i >= 0]
    states = dict(zip(moving, client.getLinkStates(body, moving, computeForwardKinematics=True)
                      if moving else ()))
    return {name: (states[i][4], states[i][5]) if i >= 0 else _link_world_frame(client, body, i)
            for name, i in index.items()}


def _link_world_frame(client, body: int, index: int) -> tuple[tuple, tuple]:
    """(position, quaternion xyzw) of a URDF link frame in the world."""
    if index >= 0:
        s = client.getLinkState(body, index, computeForwardKinematics=True)
        return s[4], s[5]
    pos, orn = client.getBasePositionAndOrientation(body)
    info = client.getDynamicsInfo(body, -1)  # the base is reported by its inertial frame
    return client.multiplyTransforms(pos, orn, *client.invertTransform(info[3], info[4]))


def robot_shapes(world) -> dict[str, tuple[Primitive, ...]]:
    """Frame -> primitives of the robot's (and the demonstrator's) links, from their URDFs."""
    out = {}
    for prefix, _, index, urdf in _bodies(world):
        visuals = urdf_visuals(urdf)
        for name in index:
            if visuals.get(name):
                out[prefix + name] = visuals[name]
    return out


def _rgba(colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    r, g, b = COLOURS.get(colour, (160, 160, 160))
    return (r / 255.0, g / 255.0, b / 255.0, alpha)


_IDENTITY_Q = (0.0, 0.0, 0.0, 1.0)


def object_shapes(world) -> dict[str, tuple[Primitive, ...]]:
    """Frame (the object's name) -> its primitive in the colour it shows now; visible only."""
    out = {}
    for name in visible_objects(world):
        spec = world.experimenter.object_spec(name)
        colour = _rgba(world.experimenter.painted_colour(name))
        d = float(spec.size_m)
        h = float(spec.height_m or spec.size_m)
        size = (d, d, d) if spec.shape == "sphere" else (d, d, h)
        out[name] = (Primitive(spec.shape, size, (0.0, 0.0, 0.0), _IDENTITY_Q, colour),)
    return out


def table_shapes(world) -> tuple[Primitive, ...]:
    """The table top and its leg, in the world frame (as scene_builder.add_table builds them)."""
    table = world.table
    if table is None:
        return ()
    thickness = 0.04
    cx, cy = table.centre_xy_m
    leg_h = max(table.top_z_m - thickness, 0.01)
    return (Primitive("box", (table.depth_m, table.width_m, thickness),
                      (cx, cy, table.top_z_m - thickness / 2), _IDENTITY_Q, _rgba("table")),
            Primitive("box", (0.08, 0.08, leg_h), (cx, cy, leg_h / 2), _IDENTITY_Q,
                      (0.35, 0.27, 0.2, 1.0)))


def camera_frames(world) -> dict[str, str]:
    """Eye -> the frame its images are taken in (OpenCV convention, a URDF link)."""
    return {eye: cam.link for eye, cam in world.robot.cameras.items()}


def camera_intrinsics(world) -> dict:
    """Eye -> the intrinsics its images are rendered with (the true ones, as the frame tree is
    the simulated body's): the log's camera calibrations."""
    return {eye: world.truth.camera_intrinsics(eye) for eye in world.robot.cameras}
