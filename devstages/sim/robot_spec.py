"""robot.yaml -> RobotSpec: joint groups, home posture, named tips, cameras, touch links.

Plain data (no pybullet), so tests and tools can read a robot folder without a simulator.
The format is described in robots/README.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml


@dataclass(frozen=True)
class GroupSpec:
    name: str
    joints: tuple[str, ...]
    max_velocity_rad_s: tuple[float, ...]
    max_force: tuple[float, ...]  # N m (revolute) or N (prismatic)


@dataclass(frozen=True)
class CameraSpec:
    name: str  # "left" / "right"
    link: str  # optical frame link (OpenCV convention: +z forward, +x right, +y down)
    width_px: int
    height_px: int
    fov_y_deg: float


@dataclass(frozen=True)
class RobotSpec:
    name: str
    directory: Path
    urdf_path: Path
    groups: dict[str, GroupSpec]
    home: dict[str, tuple[float, ...]]
    tips: dict[str, str]  # tip name -> URDF link
    cameras: dict[str, CameraSpec]
    touch: dict[str, str]  # touch sensor name -> URDF link
    table_top_z_m: float
    table_near_edge_x_m: float
    base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extra: dict = field(default_factory=dict)


def _per_joint(value, n: int, what: str, group: str) -> tuple[float, ...]:
    if isinstance(value, (int, float)):
        return (float(value),) * n
    values = tuple(float(v) for v in value)
    if len(values) != n:
        raise ValueError(f"group {group!r}: {what} has {len(values)} values for {n} joints")
    return values


def load_robot_spec(robot_dir: Path) -> RobotSpec:
    robot_dir = Path(robot_dir)
    path = robot_dir / "robot.yaml"
    raw = yaml.safe_load(path.read_text())
    groups = {}
    for name, g in (raw.get("groups") or {}).items():
        joints = tuple(g["joints"])
        groups[name] = GroupSpec(
            name=name, joints=joints,
            max_velocity_rad_s=_per_joint(g.get("max_velocity_rad_s", 2.0), len(joints),
                                          "max_velocity_rad_s", name),
            max_force=_per_joint(g.get("max_force", 10.0), len(joints), "max_force", name))
    home = {}
    for name, q in (raw.get("home") or {}).items():
        if name not in groups:
            raise ValueError(f"{path}: home names unknown group {name!r}")
        home[name] = _per_joint(q, len(groups[name].joints), "home", name)
    for name, g in groups.items():
        home.setdefault(name, (0.0,) * len(g.joints))
    cameras = {}
    for name, c in (raw.get("cameras") or {}).items():
        cameras[name] = CameraSpec(name=name, link=c["link"], width_px=int(c.get("width_px", 128)),
                                   height_px=int(c.get("height_px", 96)),
                                   fov_y_deg=float(c.get("fov_y_deg", 55.0)))
    table = raw.get("table") or {}
    return RobotSpec(
        name=raw.get("name", robot_dir.name), directory=robot_dir,
        urdf_path=robot_dir / raw.get("urdf", "robot.urdf"), groups=groups, home=home,
        tips=dict(raw.get("tips") or {}), cameras=cameras, touch=dict(raw.get("touch") or {}),
        table_top_z_m=float(table.get("top_z_m", 0.6)),
        table_near_edge_x_m=float(table.get("near_edge_x_m", 0.1)),
        base_position_m=tuple(float(v) for v in raw.get("base_position_m", (0.0, 0.0, 0.0))),
        extra={k: v for k, v in raw.items() if k not in {
            "name", "urdf", "groups", "home", "tips", "cameras", "touch", "table",
            "base_position_m"}})
