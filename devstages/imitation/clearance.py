"""Where the robot's objects may stand: its side of the table (`Region`) and, around each
object, the room the hand needs to pick it or put it down (`Clearance`, the hand's keep-out in the
frame of its approach; else a distance all round), with the rules a plan is judged by
(`PlanRules`). Plain numpy, no world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_KEPT = 200_000  # answers a Clearance keeps by position (then it starts afresh)


@dataclass(frozen=True)
class Region:
    """Where the robot can put (and pick up) an object: its own side of the table."""

    x_m: tuple[float, float] = (0.24, 0.34)
    y_m: tuple[float, float] = (-0.28, -0.10)
    grid_m: float = 0.01
    cells: tuple = ()  # the reachable grid cells, when known (else the whole rectangle's grid)

    def grid(self) -> np.ndarray:
        if self.cells:
            return np.array(self.cells, float)
        xs = np.arange(self.x_m[0], self.x_m[1] + 1e-9, self.grid_m)
        ys = np.arange(self.y_m[0], self.y_m[1] + 1e-9, self.grid_m)
        return np.array([(x, y) for x in xs for y in ys])

    def contains(self, xy) -> bool:
        return (self.x_m[0] - 1e-9 <= xy[0] <= self.x_m[1] + 1e-9
                and self.y_m[0] - 1e-9 <= xy[1] <= self.y_m[1] + 1e-9)


@dataclass(frozen=True)
class Clearance:
    """Where a neighbour's centre must not be for the hand to pick an object or put it down, in
    the frame of the grasp's approach at the object (`a` along its horizontal direction, `s` to
    its side): beside it the open jaws and the palm (|s| < side_m, -near_behind_m < a <
    ahead_m), behind it the wrist and the way in from the pre-grasp point behind-above
    (|s| < trail_side_m, a > -trail_m). The approach direction changes over the table (the
    hand points from the shoulder outwards): `yaw_nodes` ((x, y, yaw_rad), ...) samples it."""

    side_m: float = 0.085
    ahead_m: float = 0.055
    near_behind_m: float = 0.07
    trail_m: float = 0.165
    trail_side_m: float = 0.055
    yaw_nodes: tuple = ()
    lattice_m: float = 0.02  # the nodes' spacing (a lookup rounds to it)

    def __post_init__(self) -> None:
        table = {(round(x / self.lattice_m), round(y / self.lattice_m)): float(yaw)
                 for x, y, yaw in self.yaw_nodes}
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_trig", {})
        object.__setattr__(self, "_yaws", {})   # (x, y) -> yaw: the planner asks per cell
        object.__setattr__(self, "_pairs", {})  # (xa, ya, xb, yb) -> pair_clear's answer

    def yaw(self, xy) -> float:
        if not self.yaw_nodes:
            return 0.0
        at = (float(xy[0]), float(xy[1]))
        yaw = self._yaws.get(at)
        if yaw is None:
            if len(self._yaws) >= _KEPT:
                self._yaws.clear()
            yaw = self._yaws[at] = self._node_yaw(xy)
        return yaw

    def _node_yaw(self, xy) -> float:
        key = (round(float(xy[0]) / self.lattice_m), round(float(xy[1]) / self.lattice_m))
        if key in self._table:
            return self._table[key]
        nodes = np.asarray(self.yaw_nodes, float)
        i = int(np.argmin(np.sum((nodes[:, :2] - np.asarray(xy, float)[:2]) ** 2, axis=1)))
        return float(nodes[i, 2])

    def pair_clear(self, a_xy: tuple[float, float], b_xy: tuple[float, float]) -> bool:
        """Neither of two objects (plain float (x, y) pairs) in the way of the hand at the
        other: `not (blocks(a, b) or blocks(b, a))`, kept by the positions (the search over
        cells asks for the same pairs again and again)."""
        key = a_xy + b_xy
        clear = self._pairs.get(key)
        if clear is None:
            if len(self._pairs) >= _KEPT:
                self._pairs.clear()
            clear = self._pairs[key] = not (self.blocks(a_xy, b_xy) or self.blocks(b_xy, a_xy))
        return clear

    def blocks(self, obj_xy, other_xy, yaw_rad: float | None = None) -> bool:
        """Whether a neighbour at other_xy is in the way of the hand at obj_xy."""
        yaw = self.yaw(obj_xy) if yaw_rad is None else yaw_rad
        trig = self._trig.get(yaw)
        if trig is None:  # (numpy's cos and sin, once per yaw: the same numbers every call)
            trig = self._trig[yaw] = (float(np.cos(yaw)), float(np.sin(yaw)))
        cos, sin = trig
        dx = float(other_xy[0]) - float(obj_xy[0])
        dy = float(other_xy[1]) - float(obj_xy[1])
        a = dx * cos + dy * sin
        s = abs(-dx * sin + dy * cos)
        if -self.near_behind_m < a < self.ahead_m and s < self.side_m:
            return True
        return -self.trail_m < a <= -self.near_behind_m and s < self.trail_side_m


@dataclass(frozen=True)
class PlanRules:
    margin_m: float = 0.03         # the description's relation margin
    band_m: float = 0.012          # every wanted slot this clear of its threshold
    min_distance_m: float = 0.085  # between object centres (open jaws, the approach)
    kinds: tuple[str, ...] = ("lateral", "between")
    clearance: Clearance | None = None  # the hand's keep-out (else min_distance_m all round)
    # the hand's way in to an object where it stands now, for its pick: an object with a
    # neighbour there is moved only after that neighbour (the wrist and forearm come in from
    # behind-above: a standing cylinder there is knocked over and rolls off the table)
    pick_clearance: Clearance | None = None


def _pickable(layout: dict[str, np.ndarray], name: str, rules: PlanRules) -> bool:
    """Nothing in the hand's way in to `name` where it stands in `layout`."""
    c = rules.pick_clearance
    if c is None:
        return True
    return not any(c.blocks(layout[name], q) for n, q in layout.items() if n != name)


def _clear(layout: dict[str, np.ndarray], rules: PlanRules, movers) -> bool:
    """Each mover clear of every other object: neither in the other's way when the hand picks
    or puts it down."""
    c = rules.clearance
    for a in movers:
        for b, q in layout.items():
            if b == a:
                continue
            if c is None:
                if np.linalg.norm(layout[a] - q) < rules.min_distance_m:
                    return False
            elif c.blocks(layout[a], q) or c.blocks(q, layout[a]):
                return False
    return True


def _xy(layout: dict) -> dict[str, tuple[float, float]]:
    return {n: (float(p[0]), float(p[1])) for n, p in layout.items()}


def _clear_xy(xy: dict[str, tuple[float, float]], rules: PlanRules, movers) -> bool:
    """`_clear` of the layout of these plain (x, y) floats (the same answer, much cheaper)."""
    c = rules.clearance
    for a in movers:
        pa = xy[a]
        for b, pb in xy.items():
            if b == a:
                continue
            if c is None:
                if np.linalg.norm(np.array(pa) - np.array(pb)) < rules.min_distance_m:
                    return False
            elif not c.pair_clear(pa, pb):
                return False
    return True


def nearest_clear_cell(current: dict[str, np.ndarray], name: str, region: Region,
                       rules: PlanRules) -> np.ndarray | None:
    """The region's cell nearest `name`'s place where it would stand clear of every other
    object where they are (`_clear`: neither in the other's way), regardless of the relations;
    None if no cell is."""
    xy = _xy(current)
    here = np.asarray(current[name], float)[:2]
    best, best_d = None, np.inf
    for cell in region.grid():
        xy[name] = (float(cell[0]), float(cell[1]))
        d = float(np.hypot(cell[0] - here[0], cell[1] - here[1]))
        if d < best_d and _clear_xy(xy, rules, [name]):
            best, best_d = np.asarray(cell, float), d
    return best
