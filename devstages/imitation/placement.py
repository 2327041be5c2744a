"""Where to put the robot's own objects so that a described task point holds on its side of the
table (D5.2 section 4.3: "the imitation task will proceed in order to have the same spatial
relations. In case the demonstrator has made a movement and there is no difference in the ordering
of objects, the robot will mimic the absolute spatial positions").

Plain numpy, no world: a task point's relations (from one viewer of the task description) become
the *slots* of `relations.ordering_slots` (`slots`: each pair's left/right and near/far sign, each
triple's between-ness); a layout of the robot's objects, judged from the robot's own viewpoint,
reproduces the point when its slots equal them. `plan_step` searches the placement region for
where the moved object(s) go: every wanted slot true with a safety band (a noisy eye must not
judge it a coin toss), clear of the other objects (`clearance`: the hand's keep-out), as near as
possible to the preferred place (the demonstrated move's displacement, carried into the robot's
frame). `sample_layout` draws the experimenter's set-up, `plan_all` a new place for every object.
The names of `slots` and `clearance` are importable from here too.

Which viewer's relations: `viewpoint="demonstrator"` (the default) reproduces the task as the
demonstrator did it *in its own frame*: "red left of green" for the demonstrator becomes "red
left of green" for the robot, and a move towards the demonstrator becomes a move towards the
robot: imitation through the partner's perspective (seed: "establish correspondence between the
demonstrator perspective and its own (self) viewpoint"). `viewpoint="robot"` copies the scene as
the robot saw it across the table (an allocentric copy: the demonstrator's left is then its right).
"""

from __future__ import annotations

import itertools

import numpy as np

from devstages.imitation.clearance import (Clearance, PlanRules, Region, _clear, _clear_xy,
                                           _pickable, _xy, nearest_clear_cell)
from devstages.imitation.slots import (ABSENT, KINDS, VIEWPOINTS, _checks, _holds_xy,
                                       correspondence, reproduced, robot_displacement, stated,
                                       target_slots)

__all__ = ["ABSENT", "KINDS", "VIEWPOINTS", "Clearance", "PlanRules", "Region", "correspondence",
           "nearest_clear_cell", "plan_all", "plan_step", "reproduced", "robot_displacement",
           "sample_layout", "sample_moves", "stated", "target_slots"]


def plan_step(current: dict[str, np.ndarray], wanted: dict[tuple, str],
              preferred: dict[str, np.ndarray], movers: list[str], region: Region,
              rules: PlanRules, coarse_grid_m: float = 0.02,
              fixed: tuple[str, ...] = (), also=None) -> dict[str, np.ndarray] | None:
    """New (x, y) for the fewest objects (the `movers` first, then any one, then any two) making
    every wanted slot hold clearly; None when no placement in the region does. The returned
    dict is in the order the objects are to be moved (each put down clear of the others where
    they are then). Objects in `fixed` stay where they are (a pick of them failed: the hand
    cannot get at them there until a neighbour is moved). `also(xy)`: one more test the final
    layout (name -> (x, y)) must pass (room left for a later step)."""
    names = [n for n in sorted(current) if n not in fixed]
    movers = [m for m in movers if m not in fixed]
    order = list(dict.fromkeys([*movers, *names]))
    grid = region.grid()
    checks = _checks(wanted, rules.kinds)
    current_xy = _xy(current)

    def ok(xy, moved) -> bool:  # _clear and every wanted slot right (`reproduced`)
        return (_clear_xy(xy, rules, moved)
                and _holds_xy(xy, checks, rules.margin_m, rules.band_m)
                and (also is None or also(xy)))

    def cost(layout, moved) -> float:
        return float(sum(np.linalg.norm(layout[m] - preferred.get(m, current[m])) for m in moved))

    groups = [list(movers)] if movers else []
    groups += [[n] for n in order if [n] not in groups]
    groups += [list(pair) for pair in itertools.combinations(order, 2) if list(pair) not in groups]
    for group in groups:
        if len(group) > 2:
            continue
        cells = _with_preferred(grid, preferred, group[0], region.grid_m) if len(group) == 1 \
            else _coarse(grid, coarse_grid_m)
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


def _with_preferred(grid: np.ndarray, preferred: dict, name: str, grid_m: float) -> np.ndarray:
    """The region's cells and, when it lies among them, the preferred place itself: a cell is
    up to 0.7 grid steps from it, as much as an absolute step can afford to lose."""
    if name not in preferred or not len(grid):
        return grid
    at = np.asarray(preferred[name], float)[:2]
    if np.min(np.sum((grid - at) ** 2, axis=1)) > (0.75 * grid_m * np.sqrt(2.0)) ** 2:
        return grid
    return np.vstack([at[None, :], grid])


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


def _cell_choices(region: Region, cells_for: dict | None, names) -> tuple[tuple, dict]:
    """The region's cells and each of `cells_for`'s own cells, as arrays and as plain
    (x, y) floats (what the tests of a draw take)."""
    cells = region.grid()
    every = (cells, [(float(x), float(y)) for x, y in cells])
    own = {n: (c, [(float(x), float(y)) for x, y in c])
           for n, c in (cells_for or {}).items() if n in names}
    return every, own


def _draw_cell(rng: np.random.Generator, name: str, xy: dict, choices: tuple,
               rules: PlanRules, checks, judged=None) -> np.ndarray | None:
    """The first of `choices` (cells, the same as floats), in a random order, where `name` is
    clear of the others in `xy` and the `checks` hold among the `judged` objects (all of `xy`
    and `name` when None): a uniform draw among the fitting cells without testing them all."""
    cells, cells_xy = choices
    for i in rng.permutation(len(cells)):
        trial = {**xy, name: cells_xy[i]}
        seen = trial if judged is None else {m: trial[m] for m in judged}
        if _clear_xy(trial, rules, [name]) and \
                _holds_xy(seen, checks, rules.margin_m, rules.band_m):
            return np.asarray(cells[i], float)
    return None


def sample_layout(rng: np.random.Generator, names: list[str], wanted: dict[tuple, str],
                  region: Region, rules: PlanRules, restarts: int = 300,
                  cells_for: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """A random layout of `names` in the region where every wanted slot holds clearly (the
    experimenter's set-up of the robot's side: the task's first key point). Objects are put one
    by one on random grid cells that keep the slots among those placed so far: the first that
    fits of the cells in a random order (a uniform draw among the fitting ones, without testing
    them all). `cells_for`: name -> the only cells that object may take (placed first)."""
    cells_for = {n: c for n, c in (cells_for or {}).items() if n in names}
    every, own_cells = _cell_choices(region, cells_for, names)
    for _ in range(restarts):
        layout: dict[str, np.ndarray] = {}
        xy: dict[str, tuple[float, float]] = {}
        rest = [str(n) for n in rng.permutation(sorted(set(names) - set(cells_for)))]
        for n in [*sorted(cells_for), *rest]:
            # the wanted slots among the objects placed so far and this one
            checks = _checks(wanted, rules.kinds, {*layout, n})
            placed = _draw_cell(rng, n, xy, own_cells.get(n, every), rules, checks)
            if placed is None:
                break
            layout[n] = placed
            xy[n] = (float(placed[0]), float(placed[1]))
        if len(layout) == len(names):
            return layout
    raise ValueError("no layout of the robot's region makes the first key point hold: widen "
                     "region_x_m / region_y_m")


def plan_all(current: dict[str, np.ndarray], wanted: dict[tuple, str], region: Region,
             rules: PlanRules, rng: np.random.Generator, samples: int = 40,
             park: bool = False, also=None,
             cells_for: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray] | list | None:
    """The last resort when no one or two objects can be moved: a new place for every object (a
    layout as the experimenter's set-up draws them), the one of `samples` draws whose objects
    move least in total and can be put down one after the other, in that order. With `park`,
    when no draw can be reached one move per object: the moves (name, xy) of the first draw
    that can with one object put aside first (`_parked_moves`). `also(xy)`: one more test a
    draw (name -> (x, y)) must pass (room left for a later step); `cells_for` (name -> cells)
    draws those objects only there (where `also` can hold for them)."""
    names = sorted(current)
    best, best_cost, parked = None, np.inf, None
    for _ in range(samples):
        try:
            layout = sample_layout(rng, names, wanted, region, rules, restarts=20,
                                   cells_for=cells_for)
        except ValueError:
            return None
        if also is not None and not also(layout):
            continue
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


def sample_moves(rng: np.random.Generator, current: dict[str, np.ndarray],
                 wanted: dict[tuple, str], region: Region, rules: PlanRules, tries: int = 200,
                 cells_for: dict[str, np.ndarray] | None = None, also=None
                 ) -> list[tuple[str, np.ndarray]] | None:
    """Every object to a new place, drawn move by move so the moves can be made in that
    order: each object (in a random order) is picked where it stands then and put down on a
    random cell clear of every other object where that one is at that moment (moved already
    or not yet) and keeping the wanted slots among the objects already moved; `cells_for`
    (name -> cells) draws those objects only there; the final layout must pass `also`. The
    moves of the first draw of `tries` that works, else None. (`plan_all` draws final layouts
    and then looks for an order; where every object must move on a crowded region most such
    layouts have none.)"""
    names = sorted(current)
    every, own_cells = _cell_choices(region, cells_for, names)
    for _ in range(tries):
        layout = {n: np.asarray(v, float) for n, v in current.items()}
        xy = {n: (float(v[0]), float(v[1])) for n, v in layout.items()}
        moves, done = [], set()
        for n in (str(m) for m in rng.permutation(names)):
            if not _pickable(layout, n, rules):
                break
            checks = _checks(wanted, rules.kinds, {*done, n})
            placed = _draw_cell(rng, n, xy, own_cells.get(n, every), rules, checks,
                                judged=(*done, n))
            if placed is None:
                break
            layout[n], xy[n] = placed, (float(placed[0]), float(placed[1]))
            moves.append((n, placed))
            done.add(n)
        if len(moves) == len(names) and (also is None or also(xy)):
            return moves
    return None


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
