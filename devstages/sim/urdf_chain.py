"""KinematicChain from the URDF text itself: joint origins and axes exactly as written.

Reading the XML (rather than pybullet's joint info, whose parent frames are inertial frames)
keeps the numpy chain and the simulator's link frames identical by construction; a test checks
them against pybullet's forward kinematics.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devstages.kinematics import KinematicChain, homogeneous

MOVABLE = {"revolute", "continuous", "prismatic"}


def rpy_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # 4x4 parent link <- joint frame (= child link frame)
    axis: np.ndarray
    lower: float
    upper: float


def _vec(text: str | None, default) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, dtype=float)


def parse_joints(urdf_path: Path) -> dict[str, UrdfJoint]:
    """child link name -> the joint that carries it."""
    root = ET.parse(urdf_path).getroot()
    joints = {}
    for j in root.findall("joint"):
        origin = j.find("origin")
        xyz = _vec(origin.get("xyz") if origin is not None else None, (0, 0, 0))
        rpy = _vec(origin.get("rpy") if origin is not None else None, (0, 0, 0))
        axis_el = j.find("axis")
        axis = _vec(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
        limit = j.find("limit")
        lower = float(limit.get("lower", 0)) if limit is not None else 0.0
        upper = float(limit.get("upper", 0)) if limit is not None else 0.0
        if j.get("type") == "continuous":
            lower, upper = -np.pi, np.pi
        child = j.find("child").get("link")
        joints[child] = UrdfJoint(j.get("name"), j.get("type"), j.find("parent").get("link"),
                                  child, homogeneous(rpy_matrix(rpy), xyz),
                                  axis / np.linalg.norm(axis), lower, upper)
    return joints


def root_link(joints: dict[str, UrdfJoint]) -> str:
    parents = {j.parent for j in joints.values()}
    roots = parents - set(joints)
    if len(roots) != 1:
        raise ValueError(f"URDF must have one root link, found {sorted(roots)}")
    return roots.pop()


def build_chain(joints: dict[str, UrdfJoint], tip_link: str,
                base_pose: np.ndarray | None = None) -> KinematicChain:
    """Chain of every movable joint from the root link to `tip_link` (fixed joints folded in)."""
    path = []
    link = tip_link
    while link in joints:
        path.append(joints[link])
        link = joints[link].parent
    if not path and tip_link != root_link(joints):
        raise KeyError(f"unknown link {tip_link!r}")
    path.reverse()
    names, origins, axes, prismatic, lower, upper = [], [], [], [], [], []
    pending = np.eye(4)
    for j in path:
        pending = pending @ j.origin
        if j.kind in MOVABLE:
            names.append(j.name)
            origins.append(pending)
            axes.append(j.axis)
            prismatic.append(j.kind == "prismatic")
            lower.append(j.lower)
            upper.append(j.upper)
            pending = np.eye(4)
    return KinematicChain(
        joint_names=tuple(names),
        joint_origins=np.array(origins).reshape(-1, 4, 4),
        joint_axes=np.array(axes).reshape(-1, 3),
        prismatic=tuple(prismatic),
        lower=np.array(lower, dtype=float), upper=np.array(upper, dtype=float),
        base_pose=np.eye(4) if base_pose is None else np.array(base_pose, dtype=float),
        tip_offset=pending)
