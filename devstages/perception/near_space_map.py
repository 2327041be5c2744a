"""The near-space map (D5.2 section 4.2, Figure 8 left): the objects the robot has found around
it, memorised in head (proprioceptive) coordinates.

Why head coordinates: the robot re-foveates an object by driving its head back to the posture
that foveated it, and the arm-head map turns the same coordinates into an arm posture, so the
map is usable without any world frame. The 3-D estimate (triangulated with the robot's own,
possibly wrong, kinematics) is kept beside it for metrics, plots and relations.

This module is the product's interface, shared by the stage that builds it (`near_space_map`)
and the stages that use it (`reach`, `visual_grasp`, the imitation stages).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class MappedObject:
    """One object as the robot perceived it (nothing here comes from ground truth)."""

    id: int                                  # stable within one map
    colour: str                              # palette name (devstages.palette.COLOURS) it matched
    rgb: tuple[float, float, float]          # mean colour of its pixels, 0-255
    shape: str                               # "sphere" | "box" | "cylinder" | "unknown"
    head_coords: tuple[float, float, float]  # (azimuth, elevation, vergence) rad: FixationFrame
    head_rad: tuple[float, ...]              # the neck posture that foveated it
    eyes_rad: tuple[float, ...]              # the eye posture that foveated it
    position_m: tuple[float, float, float]   # 3-D estimate (robot's own kinematics)
    apparent_size_px: float                  # blob diameter in the fixating images
    size_m: float                            # metric size from apparent size and depth
    reachable: bool                          # inside the arm-head map's coverage
    reach_margin: float = 0.0                # > 0 inside coverage, < 0 outside (map units)
    extra: dict = field(default_factory=dict)  # stage-specific diagnostics (JSON-able)


class NearSpaceMap:
    """A list of mapped objects; saved as one JSON file."""

    kind = "near_space_map"

    def __init__(self, objects: list[MappedObject] | None = None) -> None:
        self.objects: list[MappedObject] = list(objects or [])

    def __len__(self) -> int:
        return len(self.objects)

    def __iter__(self):
        return iter(self.objects)

    def reachable(self) -> list[MappedObject]:
        return [o for o in self.objects if o.reachable]

    def by_colour(self, colour: str) -> list[MappedObject]:
        return [o for o in self.objects if o.colour == colour]

    def positions_m(self) -> np.ndarray:
        return np.array([o.position_m for o in self.objects], dtype=float).reshape(-1, 3)

    def to_json(self) -> dict:
        """Plain JSON (a margin not computed, NaN in memory, is null in the file)."""
        objects = [asdict(o) for o in self.objects]
        for o in objects:
            if not math.isfinite(o["reach_margin"]):
                o["reach_margin"] = None
        return {"kind": self.kind, "objects": objects}

    @classmethod
    def from_json(cls, data: dict) -> "NearSpaceMap":
        objects = []
        for o in data["objects"]:
            o = dict(o)
            for key in ("rgb", "head_coords", "head_rad", "eyes_rad", "position_m"):
                o[key] = tuple(float(v) for v in o[key])
            if o.get("reach_margin") is None:
                o["reach_margin"] = float("nan")
            objects.append(MappedObject(**o))
        return cls(objects)

    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".json":
            path = path.with_suffix(".json")
        path.write_text(json.dumps(self.to_json(), indent=1))
        return path

    @classmethod
    def load(cls, path: Path) -> "NearSpaceMap":
        return cls.from_json(json.loads(Path(path).read_text()))
