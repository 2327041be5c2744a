"""Spatial relations between objects on the table, as a viewer sees them (D5.2 section 4.3).

"The task is then codified by having objects with their physical properties (shape and color)
and their spatial relations (A between B and C; A right of B or A left of B)." Relations depend
on who looks: a viewer is a facing direction on the table (yaw about +z in the robot's world
frame, where the robot faces +x and +y is its left). The demonstrator sitting across the table
faces the robot (yaw pi): its left is the robot's right, and what is farther from the robot is
in front of the demonstrator. A demonstrator at the robot's right facing across it (yaw pi/2)
has its left towards the robot: "A left of B" for it is "A in front of B" (nearer) for the
robot, D5.2's "the blue object is on the left of the demonstrator, but it is in front of
me".

Along each axis a pair is ordered only when separated by at least `margin_m`; closer pairs are
level (no relation), as a person would not call one of two side-by-side objects "left".
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

LEFT_OF, RIGHT_OF, IN_FRONT_OF, BEHIND, BETWEEN = ("left of", "right of", "in front of", "behind",
                                                  "between")


@dataclass(frozen=True)
class Viewer:
    name: str
    yaw_rad: float  # facing direction in the robot's world frame

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """(forward, left) unit vectors on the table."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([c, s]), np.array([-s, c])

    def coordinates(self, xy_m) -> np.ndarray:
        """(N, 2) [lateral (+ left), depth (+ away from the viewer)] of world (x, y) points."""
        forward, left = self.axes()
        xy = np.atleast_2d(np.asarray(xy_m, dtype=float))[:, :2]
        return np.stack([xy @ left, xy @ forward], axis=1)


ROBOT = Viewer("robot", 0.0)


def across_the_table(yaw_deg: float = 180.0) -> Viewer:
    return Viewer("demonstrator", math.radians(yaw_deg))


@dataclass(frozen=True)
class Relation:
    subject: str
    relation: str
    objects: tuple[str, ...]

    def text(self) -> str:
        if self.relation == BETWEEN:
            return f"{self.subject} between {self.objects[0]} and {self.objects[1]}"
        return f"{self.subject} {self.relation} {self.objects[0]}"

    def as_list(self) -> list:
        return [self.subject, self.relation, *self.objects]


def describe(positions: dict[str, np.ndarray], viewer: Viewer, margin_m: float) -> list[Relation]:
    """Every relation that holds from `viewer`: for each pair, left/right and front/behind (each
    stated both ways), and every object between two others (along the viewer's left-right)."""
    names = sorted(positions)
    coords = {n: viewer.coordinates(positions[n])[0] for n in names}
    out: list[Relation] = []
    for a, b in itertools.permutations(names, 2):
        d_lat = coords[a][0] - coords[b][0]
        d_depth = coords[a][1] - coords[b][1]
        if d_lat >= margin_m:
            out.append(Relation(a, LEFT_OF, (b,)))
        elif d_lat <= -margin_m:
            out.append(Relation(a, RIGHT_OF, (b,)))
        if d_depth <= -margin_m:
            out.append(Relation(a, IN_FRONT_OF, (b,)))  # nearer to the viewer
        elif d_depth >= margin_m:
            out.append(Relation(a, BEHIND, (b,)))
    for a in names:
        for b, c in itertools.combinations([n for n in names if n != a], 2):
            la, lb, lc = coords[a][0], coords[b][0], coords[c][0]
            if min(lb, lc) + margin_m <= la <= max(lb, lc) - margin_m:
                first, second = (b, c) if lb > lc else (c, b)  # named from left to right
                out.append(Relation(a, BETWEEN, (first, second)))
    return out


# ---- comparing descriptions (what changed, and scoring against the truth) --------------------
def ordering_slots(positions: dict[str, np.ndarray], viewer: Viewer, margin_m: float,
                   band_m: float = 0.0) -> dict[tuple, str | None]:
    """Each question a description answers, with its answer: for a pair along an axis
    ("lateral"/"depth", a, b) the sign ("+", "-", "level"); for a triple ("between", a, b, c)
    "yes"/"no". With `band_m` > 0 an answer within `band_m` of a threshold is None (cannot be
    judged fairly against a noisy eye)."""
    coords = {n: viewer.coordinates(positions[n])[0] for n in positions}
    return slots_from_coordinates({n: c[0] for n, c in coords.items()},
                                  {n: c[1] for n, c in coords.items()}, margin_m, band_m)


def order_answer(d: float, margin_m: float, band_m: float = 0.0) -> str | None:
    """A lateral or depth slot from the coordinate difference d (a minus b): "+", "-", "level",
    or None within band_m of the margin (not clear)."""
    if abs(abs(d) - margin_m) < band_m:
        return None
    return "+" if d >= margin_m else "-" if d <= -margin_m else "level"


def between_answer(la: float, lb: float, lc: float, margin_m: float,
                   band_m: float = 0.0) -> str | None:
    """The between slot of a at lateral la, b at lb, c at lc: "yes", "no", or None within
    band_m of the margin (not clear)."""
    inside = min(la - min(lb, lc), max(lb, lc) - la)
    if band_m > 0 and abs(inside - margin_m) < band_m:
        return None
    return "yes" if inside >= margin_m else "no"


def slots_from_coordinates(lateral: dict, depth: dict, margin_m: float,
                           band_m: float = 0.0) -> dict[tuple, str | None]:
    """`ordering_slots` from each object's (lateral, depth) coordinates in the viewer's frame."""
    names = sorted(lateral)
    slots: dict[tuple, str | None] = {}
    for a, b in itertools.combinations(names, 2):
        slots[("lateral", a, b)] = order_answer(lateral[a] - lateral[b], margin_m, band_m)
        slots[("depth", a, b)] = order_answer(depth[a] - depth[b], margin_m, band_m)
    for a in names:
        for b, c in itertools.combinations([n for n in names if n != a], 2):
            slots[("between", a, b, c)] = between_answer(lateral[a], lateral[b], lateral[c],
                                                         margin_m, band_m)
    return slots


def orderings_equal(before: dict[str, np.ndarray], after: dict[str, np.ndarray],
                    viewer: Viewer, margin_m: float) -> bool:
    """True when no relation changed: a move that changed only distances (D5.2 Figure 9, third
    to fourth image), which the robot must then imitate by absolute positions."""
    return ordering_slots(before, viewer, margin_m) == ordering_slots(after, viewer, margin_m)


def slot_agreement(seen: dict[tuple, str | None],
                   truth: dict[tuple, str | None]) -> tuple[int, int]:
    """(correct, judged) over the slots whose true answer is clear."""
    correct = judged = 0
    for key, answer in truth.items():
        if answer is None:
            continue
        judged += 1
        correct += int(seen.get(key) == answer)
    return correct, judged
