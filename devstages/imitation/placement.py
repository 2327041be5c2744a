"""Where to put the robot's own objects so that a described task point holds on its side of the
table (D5.2 section 4.3: "the imitation task will proceed in order to have the same spatial
relations. In case the demonstrator has made a movement and there is no difference in the ordering
of objects, the robot will mimic the absolute spatial positions").

Plain numpy, no world: a task point's relations (from one viewer of the task description) become
the *slots* of `relations.ordering_slots` (each pair's left/right and near/far sign, each triple's
between-ness); a layout of the robot's objects, judged from the robot's own viewpoint, reproduces
the point when its slots equal them. `plan_step` searches the placement region for where the
moved object(s) go: every wanted slot true with a safety band (a noisy eye must not judge it a
coin toss), clear of the other objects, as near as possible to the preferred place (the
demonstrated move's displacement, carried into the robot's frame).

Which viewer's relations: `viewpoint="demonstrator"` (the default) reproduces the task as the
demonstrator did it *in its own frame*: "red left of green" for the demonstrator becomes "red
left of green" for the robot, and a move towards the demonstrator becomes a move towards the
robot: imitation through the partner's perspective (seed: "establish correspondence between the
demonstrator perspective and its own (self) viewpoint"). `viewpoint="robot"` copies the scene as
the robot saw it across the table (an allocentric copy: the demonstrator's left is then its right).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from devstages.imitation.relations import (BEHIND, BETWEEN, IN_FRONT_OF, LEFT_OF, RIGHT_OF,
                                           ROBOT, Viewer, between_answer, order_answer,
                                           ordering_slots, slots_from_coordinates)

VIEWPOINTS = ("demonstrator", "robot")
KINDS = ("lateral", "depth", "between")


def target_slots(relations: list, names: list[str]) -> dict[tuple, str]:
    """The slots (as `ordering_slots` keys them) that a relation list of one viewer states."""
    facts = {tuple(r[:2]) + tuple(r[2:]) for r in relations}
    names = sorted(names)
    slots: dict[tuple, str] = {}
    for a, b in itertools.combinations(names, 2):
        slots[("lateral", a, b)] = ("+" if (a, LEFT_OF, b) in facts else
                                    "-" if (a, RIGHT_OF, b) in facts else "level")
        slots[("depth", a, b)] = ("+" if (a, BEHIND, b) in facts else
                                  "-" if (a, IN_FRONT_OF, b) in facts else "level")
    for a in names:
        for b, c in itertools.combinations([n for n in names if n != a], 2):
            yes = (a, BETWEEN, b, c) in facts or (a, BETWEEN, c, b) in facts
            slots[("between", a, b, c)] = "yes" if yes else "no"
    return slots


ABSENT = ("level", "no")  # the answers that state no relation (side by side, not between)
_KEPT = 200_000  # answers a Clearance keeps by position (then it starts afresh)


def stated(wanted: dict[tuple, str]) -> dict[tuple, str]:
    """Only the relations the description states (A left of B, A between B and C): a pair the
    demonstrator left side by side may be ordered either way on the robot's smaller table."""
    return {k: v for k, v in wanted.items() if v not in ABSENT}


def reproduced(layout_xy: dict[str, np.ndarray], wanted: dict[tuple, str], kinds, margin_m: float,
               band_m: float = 0.0) -> tuple[int, int]:
    """(slots right, slots judged) of the wanted ones of `kinds`, the layout seen by the robot.
    With `band_m`, a slot within the band of its threshold counts as wrong (not clear)."""
    seen = _robot_slots(layout_xy, margin_m, band_m)
    right = judged = 0
    for key, answer in wanted.items():
        if key[0] not in kinds:
            continue
        judged += 1
        right += int(seen.get(key) == answer)
    return right, judged


def _robot_slots(layout_xy: dict, margin_m: float, band_m: float) -> dict[tuple, str | None]:
    """`relations.ordering_slots` from the robot's own viewpoint, in plain floats: its lateral
    coordinate is y and its depth x exactly (yaw 0), so the answers are the same, at a
    fraction of the cost (the planner asks it for every candidate layout)."""
    return slots_from_coordinates({n: float(xy[1]) for n, xy in layout_xy.items()},
                                  {n: float(xy[0]) for n, xy in layout_xy.items()},
                                  margin_m, band_m)


def robot_displacement(delta_xy, viewer: Viewer) -> np.ndarray:
    """A displacement seen in the world frame, carried into the robot's own frame as `viewer`
    has it: its (lateral, depth) become the robot's (left, away)."""
    lateral, depth = viewer.coordinates(np.asarray(delta_xy, float)[:2])[0]
    return np.array([depth, lateral])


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


def _holds_xy(xy: dict[str, tuple[float, float]], checks: list | None, margin_m: float,
              band_m: float) -> bool:
    """Whether every (key, answer) of `checks` holds in the layout seen by the robot: what
    `reproduced(...)` counting all of them right says (relations' own slot answers, only for
    the wanted slots, stopping at the first wrong one). `checks` None: a slot no layout can
    show (`_checks`)."""
    if checks is None:
        return False
    for key, answer in checks:
        try:
            if key[0] == "between":
                seen = between_answer(xy[key[1]][1], xy[key[2]][1], xy[key[3]][1], margin_m,
                                      band_m)
            else:
                pa, pb = xy[key[1]], xy[key[2]]
                d = pa[1] - pb[1] if key[0] == "lateral" else pa[0] - pb[0]
                seen = order_answer(d, margin_m, band_m)
        except KeyError:
            return False  # a slot of an object not in the layout is never judged right
        if seen != answer:
            return False
    return True


def _checks(wanted: dict[tuple, str], kinds, names=None) -> list | None:
    """The (key, answer) pairs of `wanted` of `kinds` (with all of the key's objects among
    `names`, if given), for `_holds_xy`; None if one is a key `ordering_slots` never makes
    (its answer is never seen right)."""
    out = []
    for key, answer in wanted.items():
        if key[0] not in kinds or (names is not None and not set(key[1:]) <= names):
            continue
        if key[0] in ("lateral", "depth"):
            valid = len(key) == 3 and key[1] < key[2]
        else:
            valid = (key[0] == "between" and len(key) == 4 and key[2] < key[3]
                     and key[1] not in key[2:])
        if not valid:
            return None
        out.append((key, answer))
    return out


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


def plan_step(current: dict[str, np.ndarray], wanted: dict[tuple, str],
              preferred: dict[str, np.ndarray], movers: list[str], region: Region,
              rules: PlanRules, coarse_grid_m: float = 0.02,
              fixed: tuple[str, ...] = ()) -> dict[str, np.ndarray] | None:
    """New (x, y) for the fewest objects (the `movers` first, then any one, then any two) making
    every wanted slot hold clearly; None when no placement in the region does. The returned
    dict is in the order the objects are to be moved (each put down clear of the others where
    they are then). Objects in `fixed` stay where they are (a pick of them failed: the hand
    cannot get at them there until a neighbour is moved)."""
    names = [n for n in sorted(current) if n not in fixed]
    movers = [m for m in movers if m not in fixed]
    order = list(dict.fromkeys([*movers, *names]))
    grid = region.grid()
    checks = _checks(wanted, rules.kinds)
    current_xy = _xy(current)

    def ok(xy, moved) -> bool:  # _clear and every wanted slot right (`reproduced`)
        return (_clear_xy(xy, rules, moved)
                and _holds_xy(xy, checks, rules.margin_m, rules.band_m))

    def cost(layout, moved) -> float:
        return float(sum(np.linalg.norm(layout[m] - preferred.get(m, current[m])) for m in moved))

    groups = [list(movers)] if movers else []
    groups += [[n] for n in order if [n] not in groups]
    groups += [list(pair) for pair in itertools.combinations(order, 2) if list(pair) not in groups]
    for group in groups:
        if len(group) > 2:
            continue
        cells = grid if len(group) == 1 else _coarse(grid, coarse_grid_m)
        cells_xy = [(float(x), float(y)) for x, y in cells]
        best, best_cost = None, np.inf
        for combo, combo_xy in zip(itertools.product(cells, repeat=len(group)),
                                   itertools.product(cells_xy, repeat=len(group))):
            xy = dict(current_xy)
            for name, cell in zip(group, combo_xy):
                xy[name] = cell
            if not ok(xy, group):
                continue
            layout = {n: np.asarray(p, float) for n, p in current.items()}
            for name, cell in zip(group, combo):
                layout[name] = np.asarray(cell, float)
            c = cost(layout, group)
            if c >= best_cost:
                continue
            order = _feasible_order(current, layout, group, rules)
            if order is not None:
                best, best_cost = {n: layout[n] for n in order}, c
        if best is not None:
            return best
    return None


def _feasible_order(current: dict[str, np.ndarray], final: dict[str, np.ndarray], group,
                    rules: PlanRules) -> list[str] | None:
    """An order in which the objects of `group` can be moved one at a time so that each is put
    down clear of where the others are at that moment (the first must not land on the second's
    old place), and each can be picked where it stands then (`PlanRules.pick_clearance`); None
    if no order is."""
    for order in itertools.permutations(group):
        layout = {n: np.asarray(p, float) for n, p in current.items()}
        fine = True
        for name in order:
            if not _pickable(layout, name, rules):
                fine = False
                break
            layout[name] = final[name]
            if not _clear(layout, rules, [name]):
                fine = False
                break
        if fine:
            return list(order)
    return None


def _coarse(cells: np.ndarray, step_m: float) -> np.ndarray:
    """Every cell on a `step_m` lattice (for the search over two objects at once)."""
    on = np.all(np.abs(np.round(cells / step_m) * step_m - cells) < 1e-6, axis=1)
    return cells[on] if on.any() else cells


def sample_layout(rng: np.random.Generator, names: list[str], wanted: dict[tuple, str],
                  region: Region, rules: PlanRules, restarts: int = 300) -> dict[str, np.ndarray]:
    """A random layout of `names` in the region where every wanted slot holds clearly (the
    experimenter's set-up of the robot's side: the task's first key point). Objects are put one
    by one on random grid cells that keep the slots among those placed so far: the first that
    fits of the cells in a random order (a uniform draw among the fitting ones, without testing
    them all)."""
    cells = region.grid()
    cells_xy = [(float(x), float(y)) for x, y in cells]
    for _ in range(restarts):
        layout: dict[str, np.ndarray] = {}
        xy: dict[str, tuple[float, float]] = {}
        for n in rng.permutation(sorted(names)):
            n = str(n)
            # the wanted slots among the objects placed so far and this one
            checks = _checks(wanted, rules.kinds, {*layout, n})
            placed = None
            for i in rng.permutation(len(cells)):
                trial = {**xy, n: cells_xy[i]}
                if (_clear_xy(trial, rules, [n])
                        and _holds_xy(trial, checks, rules.margin_m, rules.band_m)):
                    placed = cells[i]
                    break
            if placed is None:
                break
            layout[n] = np.array(placed, float)
            xy[n] = (float(layout[n][0]), float(layout[n][1]))
        if len(layout) == len(names):
            return layout
    raise ValueError("no layout of the robot's region makes the first key point hold: widen "
                     "region_x_m / region_y_m")


def correspondence(described: list[dict], own: list[dict]) -> dict[str, int]:
    """Description object name -> index into `own` (the robot's objects, each with colour and
    shape): the same colour and shape first, then the same colour, then in order."""
    out: dict[str, int] = {}
    free = list(range(len(own)))
    for test in (lambda d, o: d["colour"] == o["colour"] and d["shape"] == o["shape"],
                 lambda d, o: d["colour"] == o["colour"],
                 lambda d, o: True):
        for d in described:
            if d["name"] in out:
                continue
            for i in free:
                if test(d, own[i]):
                    out[d["name"]] = i
                    free.remove(i)
                    break
    return out


def plan_all(current: dict[str, np.ndarray], wanted: dict[tuple, str], region: Region,
             rules: PlanRules, rng: np.random.Generator, samples: int = 40,
             park: bool = False) -> dict[str, np.ndarray] | list | None:
    """The last resort when no one or two objects can be moved: a new place for every object (a
    layout as the experimenter's set-up draws them), the one of `samples` draws whose objects
    move least in total and can be put down one after the other, in that order. With `park`,
    when no draw can be reached one move per object: the moves (name, xy) of the first draw
    that can with one object put aside first (`_parked_moves`)."""
    names = sorted(current)
    best, best_cost, parked = None, np.inf, None
    for _ in range(samples):
        try:
            layout = sample_layout(rng, names, wanted, region, rules, restarts=20)
        except ValueError:
            return None
        moved = [n for n in names if np.linalg.norm(layout[n] - current[n]) > 1e-6]
        c = float(sum(np.linalg.norm(layout[n] - current[n]) for n in moved))
        if c >= best_cost:
            continue
        order = _feasible_order(current, layout, moved, rules)
        if order is not None:
            best, best_cost = {n: layout[n] for n in order}, c
        elif park and best is None and parked is None:
            parked = _parked_moves(current, layout, moved, region, rules)
    return best if best is not None else parked


def _parked_moves(current: dict[str, np.ndarray], final: dict[str, np.ndarray], moved,
                  region: Region, rules: PlanRules, candidates: int = 24
                  ) -> list[tuple[str, np.ndarray]] | None:
    """Moves reaching `final` when no order of single moves does (a row reversed on a side of
    the table too small to pass one object by another): one object is first put aside on a
    free cell (the nearest to it that is clear of the others where they are then), then every
    object goes to its place one at a time. The cells tried (`candidates` of them) are those
    farthest from every other object, where it is and where it goes. None if no such cell and
    order exists."""
    cells = region.grid()
    for name in moved:
        others = np.array([q for n, q in current.items() if n != name]
                          + [q for n, q in final.items() if n != name], float)
        room = np.min(np.linalg.norm(cells[:, None, :] - others[None, :, :], axis=2), axis=1)
        if not _pickable(current, name, rules):
            continue
        for i in np.argsort(-room)[:candidates]:
            aside = {**current, name: cells[i]}
            if not _clear(aside, rules, [name]):
                continue
            order = _feasible_order(aside, final, moved, rules)
            if order is not None:
                return [(name, np.asarray(cells[i], float))] + [(n, final[n]) for n in order]
    return None
