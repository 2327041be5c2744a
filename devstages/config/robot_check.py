"""The robot a config names: its folder found by name or path, and checked (robot.yaml parses,
its URDF exists and has the joints, links and limits robot.yaml names) before a simulator opens."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from devstages.config.errors import InputError, did_you_mean
from devstages.config.robot_yaml_check import robot_yaml_problems
from devstages.config.tree import is_file
from devstages.config.urdf_check import urdf_problems
from devstages.config.yaml_io import read_yaml

REPO_ROOT = Path(__file__).resolve().parents[2]


def resolve_robot(name: Any, config_path: Path, where: tuple[str, str]) -> Path:
    """A robot folder (with robot.yaml) by name (robots/<name>) or by path."""
    if not isinstance(name, str) or not name:
        raise InputError(*where, "expected a robot name (a folder in robots/) or a path")
    candidates = []
    as_path = Path(name)
    if "/" in name or as_path.is_absolute():
        candidates += [config_path.parent / as_path, Path.cwd() / as_path]
    else:
        candidates += [config_path.parent.parent / "robots" / name,
                       config_path.parent / "robots" / name,
                       Path.cwd() / "robots" / name, REPO_ROOT / "robots" / name]
    for folder in candidates:
        if is_file(folder / "robot.yaml"):
            return folder.resolve()
    known = sorted({p.parent.name for root in {REPO_ROOT / "robots", Path.cwd() / "robots"}
                    if root.is_dir() for p in root.glob("*/robot.yaml")})
    raise InputError(*where, f"no robot folder with a robot.yaml for '{name}'"
                     + did_you_mean(name, known))


def check_robot_folder(robot_dir: Path):
    """The robot's YAML parses and names a URDF that exists (before any simulator opens)."""
    from devstages.sim.robot_spec import load_robot_spec

    shown = str(robot_dir / "robot.yaml")
    raw = read_yaml(robot_dir / "robot.yaml", shown)  # syntax errors with line numbers
    for key, message in robot_yaml_problems(raw):
        raise InputError(shown, key, message)
    try:
        spec = load_robot_spec(robot_dir)
    except (KeyError, ValueError, TypeError, AttributeError) as exc:
        raise InputError(shown, "", f"invalid robot description: {exc}") from None
    if not spec.urdf_path.is_file():
        raise InputError(shown, "urdf", f"no such file: {spec.urdf_path}")
    for key, message in urdf_problems(spec.urdf_path):
        raise InputError(str(spec.urdf_path), key, message)
    for key, message in _robot_urdf_problems(spec):
        raise InputError(shown, key, message)
    return spec


def robot_needs_problems(needs, spec) -> list[tuple[str, str]]:
    """What a stage's `robot_needs` ({"groups": names, "tips": ..., "cameras": ...,
    "touch": ...}) asks of the robot and robot.yaml does not declare, as (key, what is
    missing)."""
    have = {"groups": spec.groups, "tips": spec.tips, "cameras": spec.cameras,
            "touch": spec.touch}
    problems = []
    for section, names in needs.items():
        for name in names:
            if name not in have[section]:
                known = ", ".join(sorted(have[section])) or "none"
                problems.append((f"{section}.{name}", f"is missing ({section} of this robot: "
                                 f"{known})"))
    return problems


def _robot_urdf_problems(spec) -> list[tuple[str, str]]:
    """What robot.yaml names must exist in its URDF (joints of each group, links of tips,
    cameras and touch sensors) and the home posture within the URDF limits: checked here so a
    misnamed joint is bad input before a simulator opens, not a crash when the world loads."""
    import xml.etree.ElementTree as ET

    from devstages.sim.urdf_chain import MOVABLE, parse_joints

    try:
        joints = parse_joints(spec.urdf_path)
    except (ET.ParseError, AttributeError, ValueError) as exc:
        return [("urdf", f"cannot read the URDF {spec.urdf_path.name}: {exc}")]
    by_name = {j.name: j for j in joints.values()}
    links = set(joints) | {j.parent for j in joints.values()}
    problems = []
    for group in spec.groups.values():
        unknown = [j for j in group.joints if j not in by_name]
        if unknown:
            problems.append((f"groups.{group.name}.joints", "not joints of the URDF: "
                             + ", ".join(unknown) + did_you_mean(unknown[0], by_name)))
            continue
        fixed = [j for j in group.joints if by_name[j].kind not in MOVABLE]
        twice = sorted({j for j in group.joints if group.joints.count(j) > 1})
        if fixed or twice:
            problems.append((f"groups.{group.name}.joints",
                             f"fixed joints cannot be driven: {', '.join(fixed)}" if fixed
                             else f"listed twice: {', '.join(twice)}"))
            continue
        for joint, q in zip(group.joints, spec.home.get(group.name, ())):
            j = by_name[joint]
            if j.kind != "continuous" and not j.lower - 1e-9 <= q <= j.upper + 1e-9:
                problems.append((f"home.{group.name}", f"{joint} = {q:g} is outside its URDF "
                                 f"limits [{j.lower:g}, {j.upper:g}]"))
    for section, names in (("tips", spec.tips),
                           ("cameras", {n: c.link for n, c in spec.cameras.items()}),
                           ("touch", spec.touch)):
        for name, link in names.items():
            if link not in links:
                problems.append((f"{section}.{name}", f"'{link}' is not a link of the URDF"
                                 + did_you_mean(link, links)))
    return problems


def robot_fingerprint(robot_dir: Path) -> str:
    """sha256 over robot.yaml and the URDF it names, so a changed robot is noticed."""
    import hashlib

    from devstages.sim.robot_spec import load_robot_spec

    digest = hashlib.sha256()
    for path in (robot_dir / "robot.yaml", load_robot_spec(robot_dir).urdf_path):
        digest.update(path.read_bytes())
    return digest.hexdigest()
