"""robot.yaml's own shape, key by key, before it is read into a RobotSpec: every value the
world and the stages use has the right type and a usable size (a camera of width 0, a servo
speed of -1 or a home angle of NaN is bad input here, not a crash when the world loads)."""

from __future__ import annotations

import math
from typing import Any, Iterator, Mapping

MAX_IMAGE_PX = 1024  # a robot camera's width and height, as scene.image allows
MAX_FOV_DEG = 170.0

Problem = tuple[str, str]  # (key path in robot.yaml, message)


def robot_yaml_problems(raw: Any) -> Iterator[Problem]:
    """Each problem of a parsed robot.yaml as (key path, message); the first is reported."""
    if not isinstance(raw, Mapping):
        yield "", "the top level must be a mapping (robot.yaml format: docs/robots.md)"
        return
    for key in ("name", "urdf"):
        if key in raw and (not isinstance(raw[key], str) or not raw[key]):
            yield key, f"expected a non-empty string, got {_describe(raw[key])}"
    yield from _groups(raw.get("groups"))
    groups = raw.get("groups") if isinstance(raw.get("groups"), Mapping) else {}
    yield from _home(raw.get("home"), groups)
    for section in ("tips", "touch"):
        yield from _names(raw.get(section), section)
    yield from _cameras(raw.get("cameras"))
    table = raw.get("table")
    if table is not None:
        if not isinstance(table, Mapping):
            yield "table", f"expected a mapping, got {_describe(table)}"
        else:
            for key in ("top_z_m", "near_edge_x_m"):
                if key in table:
                    yield from _number(table[key], f"table.{key}")
    if "base_position_m" in raw:
        yield from _numbers(raw["base_position_m"], "base_position_m", 3)


def _groups(groups: Any) -> Iterator[Problem]:
    if not isinstance(groups, Mapping) or not groups:
        yield "groups", "expected a mapping of joint groups (group: {joints: [...]})"
        return
    for name, group in groups.items():
        where = f"groups.{name}"
        if not isinstance(group, Mapping):
            yield where, f"expected a mapping with 'joints', got {_describe(group)}"
            continue
        joints = group.get("joints")
        if not isinstance(joints, list) or not joints \
                or not all(isinstance(j, str) and j for j in joints):
            yield f"{where}.joints", "expected a non-empty list of URDF joint names"
            continue
        for key in ("max_velocity_rad_s", "max_force"):
            if key in group:
                yield from _per_joint(group[key], f"{where}.{key}", len(joints), positive=True)


def _home(home: Any, groups: Mapping) -> Iterator[Problem]:
    if home is None:
        return
    if not isinstance(home, Mapping):
        yield "home", f"expected a mapping of group: posture, got {_describe(home)}"
        return
    for name, q in home.items():
        group = groups.get(name)
        if not isinstance(group, Mapping):
            yield f"home.{name}", f"names no joint group; groups: {', '.join(map(str, groups))}"
        elif isinstance(group.get("joints"), list):
            yield from _per_joint(q, f"home.{name}", len(group["joints"]), positive=False)


def _names(names: Any, section: str) -> Iterator[Problem]:
    if names is None:
        return
    if not isinstance(names, Mapping):
        yield section, f"expected a mapping of name: URDF link, got {_describe(names)}"
        return
    for name, link in names.items():
        if not isinstance(link, str) or not link:
            yield f"{section}.{name}", f"expected a URDF link name, got {_describe(link)}"


def _cameras(cameras: Any) -> Iterator[Problem]:
    if cameras is None:
        return
    if not isinstance(cameras, Mapping):
        yield "cameras", f"expected a mapping of eye: camera, got {_describe(cameras)}"
        return
    for eye, cam in cameras.items():
        where = f"cameras.{eye}"
        if not isinstance(cam, Mapping):
            yield where, f"expected a mapping with link, width_px, height_px, fov_y_deg, got " \
                         f"{_describe(cam)}"
            continue
        if not isinstance(cam.get("link"), str) or not cam.get("link"):
            yield f"{where}.link", "expected the URDF link of the camera's optical frame"
        for key in ("width_px", "height_px"):
            value = cam.get(key, 1)
            if isinstance(value, bool) or not isinstance(value, int) \
                    or not 1 <= value <= MAX_IMAGE_PX:
                yield f"{where}.{key}", f"expected an int from 1 to {MAX_IMAGE_PX}, got " \
                                        f"{_describe(value)}"
        fov = cam.get("fov_y_deg", 55.0)
        if not _is_number(fov) or not 0.0 < fov <= MAX_FOV_DEG:
            yield f"{where}.fov_y_deg", f"expected a number above 0 and at most " \
                                        f"{MAX_FOV_DEG:g}, got {_describe(fov)}"


def _per_joint(value: Any, where: str, n: int, *, positive: bool) -> Iterator[Problem]:
    values = [value] if not isinstance(value, list) else value
    if isinstance(value, list) and len(value) != n:
        yield where, f"has {len(value)} values for {n} joints (one value, or one per joint)"
        return
    for v in values:
        if not _is_number(v) or (positive and v <= 0):
            kind = "a positive number" if positive else "a number"
            yield where, f"expected {kind} (or one per joint), got {_describe(v)}"
            return


def _number(value: Any, where: str) -> Iterator[Problem]:
    if not _is_number(value):
        yield where, f"expected a finite number, got {_describe(value)}"


def _numbers(value: Any, where: str, n: int) -> Iterator[Problem]:
    if not isinstance(value, list) or len(value) != n or not all(map(_is_number, value)):
        yield where, f"expected a list of {n} finite numbers, got {_describe(value)}"


def _is_number(value: Any) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
