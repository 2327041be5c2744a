"""A robot's URDF read as the world will read it, before a simulator opens: links and joints
named and joined (every joint's parent and child link exists, one root, no link carried twice),
every number a finite number (origins, axes, limits, masses, shapes) and every mesh file
present. Each problem is a key path in the URDF, e.g. `joint[elbow].origin.xyz`."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterator

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
Problem = tuple[str, str]  # (key path in the URDF, message)


def urdf_problems(urdf_path: Path) -> Iterator[Problem]:
    """Each problem of the URDF as (key path, message); the first is reported."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (ET.ParseError, OSError) as exc:
        yield "", f"cannot read the URDF: {exc}"
        return
    if root.tag != "robot":
        yield "", f"the root element is <{root.tag}>, not <robot>"
        return
    links = []
    for i, link in enumerate(root.findall("link")):
        name = link.get("name")
        if not name:
            yield f"link[{i}]", "a <link> without a name"
            return
        links.append(name)
        yield from _link(link, f"link[{name}]", urdf_path.parent)
    if not links:
        yield "", "the URDF has no <link>"
        return
    yield from _joints(root, set(links))


def _joints(root: ET.Element, links: set[str]) -> Iterator[Problem]:
    carried: dict[str, str] = {}
    parents: set[str] = set()
    for i, joint in enumerate(root.findall("joint")):
        name = joint.get("name")
        where = f"joint[{name or i}]"
        if not name:
            yield where, "a <joint> without a name"
            return
        if joint.get("type") not in JOINT_TYPES:
            yield f"{where}.type", f"'{joint.get('type')}' is not one of: " \
                                   f"{', '.join(JOINT_TYPES)}"
        for end in ("parent", "child"):
            element = joint.find(end)
            link = element.get("link") if element is not None else None
            if link not in links:
                yield f"{where}.{end}", (f"link '{link}' is not a <link> of the URDF"
                                         if link else f"no <{end} link=...>")
                return
        child, parent = joint.find("child").get("link"), joint.find("parent").get("link")
        if child in carried:
            yield f"{where}.child", f"link '{child}' is already the child of joint " \
                                    f"'{carried[child]}'"
            return
        carried[child] = name
        parents.add(parent)
        yield from _pose(joint.find("origin"), f"{where}.origin")
        yield from _axis(joint.find("axis"), f"{where}.axis.xyz")
        yield from _limit(joint.find("limit"), f"{where}.limit")
    roots = sorted(links - set(carried))
    if len(roots) != 1:
        yield "", f"the URDF must have one root link, found {len(roots)}: " \
                  f"{', '.join(roots[:6])}" + (" (a loop of joints)" if not roots else "")


def _link(link: ET.Element, where: str, folder: Path) -> Iterator[Problem]:
    inertial = link.find("inertial")
    if inertial is not None:
        yield from _pose(inertial.find("origin"), f"{where}.inertial.origin")
        mass = inertial.find("mass")
        if mass is not None:
            yield from _numbers(mass.get("value"), f"{where}.inertial.mass.value", 1, low=0.0)
        inertia = inertial.find("inertia")
        if inertia is not None:
            for key, value in inertia.attrib.items():
                yield from _numbers(value, f"{where}.inertial.inertia.{key}", 1)
    for kind in ("visual", "collision"):
        for i, part in enumerate(link.findall(kind)):
            at = f"{where}.{kind}[{i}]"
            yield from _pose(part.find("origin"), f"{at}.origin")
            geometry = part.find("geometry")
            if geometry is not None:
                yield from _geometry(geometry, f"{at}.geometry", folder)


def _geometry(geometry: ET.Element, where: str, folder: Path) -> Iterator[Problem]:
    sizes = {"box": (("size", 3),), "sphere": (("radius", 1),),
             "cylinder": (("radius", 1), ("length", 1)), "capsule": (("radius", 1), ("length", 1))}
    for shape in geometry:
        for key, n in sizes.get(shape.tag, ()):
            yield from _numbers(shape.get(key), f"{where}.{shape.tag}.{key}", n, low=0.0,
                                positive=True)
        if shape.tag == "mesh":
            filename = shape.get("filename") or ""
            path = folder / filename.removeprefix("file://")
            if not filename or filename.startswith("package://") or not path.is_file():
                yield f"{where}.mesh.filename", f"no such mesh file: {filename or '(none)'} " \
                                                f"(relative to {folder})"
            if shape.get("scale") is not None:
                yield from _numbers(shape.get("scale"), f"{where}.mesh.scale", 3)


def _pose(origin: ET.Element | None, where: str) -> Iterator[Problem]:
    if origin is None:
        return
    for key in ("xyz", "rpy"):
        if origin.get(key) is not None:
            yield from _numbers(origin.get(key), f"{where}.{key}", 3)


def _axis(axis: ET.Element | None, where: str) -> Iterator[Problem]:
    if axis is None or axis.get("xyz") is None:
        return
    bad = list(_numbers(axis.get("xyz"), where, 3))
    if bad:
        yield from bad
    elif all(float(v) == 0.0 for v in axis.get("xyz").split()):
        yield where, "the axis is zero (a joint needs a direction)"


def _limit(limit: ET.Element | None, where: str) -> Iterator[Problem]:
    if limit is None:
        return
    for key in ("lower", "upper", "effort", "velocity"):
        if limit.get(key) is not None:
            yield from _numbers(limit.get(key), f"{where}.{key}", 1)
    try:
        lower, upper = float(limit.get("lower", 0)), float(limit.get("upper", 0))
    except ValueError:
        return
    if lower > upper:
        yield f"{where}.lower", f"lower {lower:g} is above upper {upper:g}"


def _numbers(text: str | None, where: str, n: int, *, low: float | None = None,
             positive: bool = False) -> Iterator[Problem]:
    """`text` holds n finite numbers (each >= low, or > 0 with positive)."""
    what = "a finite number" if n == 1 else f"{n} finite numbers"
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        yield where, f"expected {what}, got '{_short(text)}'"
        return
    if len(values) != n or not all(math.isfinite(v) for v in values):
        yield where, f"expected {what}, got '{_short(text)}'"
    elif positive and any(v <= 0 for v in values):
        yield where, f"expected positive sizes, got '{_short(text)}'"
    elif low is not None and any(v < low for v in values):
        yield where, f"expected at least {low:g}, got '{_short(text)}'"


def _short(text: str | None) -> str:
    text = text or ""
    return text if len(text) <= 40 else text[:37] + "..."
