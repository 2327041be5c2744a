"""Random demonstrations of a table task for `observe_task` (trial set-up, plain numpy).

A task: objects laid out where the demonstrator can reach them, then `n_moves` moves (pick an
object, place it elsewhere, hand back to rest, hold the pose a moment, as a person showing a
task does). Every move but one changes some ordering of the objects ("A left of B" becomes "B
left of A"); one move, at a random place in the sequence, changes no ordering, only distances
(D5.2 Figure 9, third to fourth image). Layouts keep every separation out of the band around the
relation margin that is not scored (`clear_m`), so a relation is a fact of the task, not a coin
toss, and each initial layout puts some pair close to the margin on purpose (`near_m`, `near_pairs`):
a left/right separation that a robot judging by eye with a few millimetres of error could get
wrong.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.imitation.relations import ROBOT, orderings_equal, ordering_slots


@dataclass(frozen=True)
class TaskArea:
    x_m: tuple[float, float] = (0.40, 0.58)
    y_m: tuple[float, float] = (-0.16, 0.32)
    shoulder_xy_m: tuple[float, float] = (0.85, 0.12)
    reach_m: float = 0.47  # horizontal reach of the demonstrator's hand from its shoulder
    rest_xy_m: tuple[float, float] = (0.65, 0.12)  # keep objects away from the resting hand
    rest_clearance_m: float = 0.12
    min_distance_m: float = 0.09  # between object centres
    margin_m: float = 0.03  # the relation margin (relations.py)
    clear_m: float = 0.01  # a separation is kept at least this far from the margin
    near_m: float = 0.025  # ... and in each initial layout `near_pairs` pairs' left-right
    near_pairs: int = 1  # separations are at most this far from it (0: no such demand)
    # two objects of one colour are kept this far apart across the robot's view (its y): one
    # behind the other they would be a single blob in its eyes, which colour cannot split
    same_colour: tuple[tuple[str, str], ...] = ()
    apart_m: float = 0.07

    def admits(self, xy: np.ndarray) -> bool:
        return (self.x_m[0] <= xy[0] <= self.x_m[1] and self.y_m[0] <= xy[1] <= self.y_m[1]
                and np.linalg.norm(xy - self.shoulder_xy_m) <= self.reach_m
                and np.linalg.norm(xy - self.rest_xy_m) >= self.rest_clearance_m)

    def clear_layout(self, layout: dict[str, np.ndarray]) -> bool:
        for a, b in self.same_colour:
            if a in layout and b in layout and abs(layout[a][1] - layout[b][1]) < self.apart_m:
                return False
        names = sorted(layout)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                d = layout[a] - layout[b]
                if np.linalg.norm(d) < self.min_distance_m:
                    return False
                if any(abs(abs(c) - self.margin_m) < self.clear_m for c in d):
                    return False
        for a in names:
            for b in names:
                for c in names:
                    if len({a, b, c}) < 3 or b > c:
                        continue
                    la, lb, lc = layout[a][1], layout[b][1], layout[c][1]
                    inside = min(la - min(lb, lc), max(lb, lc) - la)
                    if abs(inside - self.margin_m) < self.clear_m:
                        return False
        return True

    def near_count(self, layout: dict[str, np.ndarray]) -> int:
        """Pairs whose left-right (robot's y) separation lies within `near_m` of the margin."""
        names = sorted(layout)
        return sum(abs(abs(layout[a][1] - layout[b][1]) - self.margin_m) < self.near_m
                   for i, a in enumerate(names) for b in names[i + 1:])


@dataclass(frozen=True)
class PlannedTask:
    layout_m: dict[str, tuple[float, float]]  # initial (x, y) of each object
    moves: tuple[tuple[str, tuple[float, float], str], ...]  # (object, to (x, y), kind)
    steps: tuple[dict, ...]  # demonstrator script (reach/pick/place/rest/pause mappings)


def _sample_point(rng, area: TaskArea) -> np.ndarray:
    for _ in range(1000):
        xy = np.array([rng.uniform(*area.x_m), rng.uniform(*area.y_m)])
        if area.admits(xy):
            return xy
    raise ValueError("the task area admits no point: check x_m, y_m and reach_m")


def random_task(rng: np.random.Generator, names: list[str], *, n_moves: int = 3,
                area: TaskArea = TaskArea(), hold_s: float = 0.8,
                tries: int = 1500) -> PlannedTask:
    """A task over `names` (at least two objects); raises ValueError if none can be drawn."""
    if len(names) < 2:
        raise ValueError("a task needs at least two objects")
    for _ in range(30):  # some layouts leave no object room for a move of the wanted kind
        try:
            return _draw_task(rng, names, n_moves, area, hold_s, tries)
        except _NoMove:
            continue
    raise ValueError(f"no task of {n_moves} moves over {names} fits the task area")


class _NoMove(Exception):
    pass


def _draw_task(rng, names, n_moves, area, hold_s, tries) -> PlannedTask:
    for _ in range(200):
        layout = {}
        for n in names:
            for _ in range(200):
                layout[n] = _sample_point(rng, area)
                if area.clear_layout(layout):
                    break
            else:
                break
        else:
            if area.near_count(layout) >= min(area.near_pairs, len(names) - 1):
                break
    else:
        raise ValueError("no clear initial layout found in the task area")
    initial = {n: tuple(float(v) for v in xy) for n, xy in layout.items()}
    absolute_at = int(rng.integers(n_moves)) if n_moves > 0 else -1
    moves, steps = [], [{"action": "pause", "duration_s": hold_s}]
    last = None
    for k in range(n_moves):
        want_absolute = k == absolute_at
        for _ in range(tries):
            name = names[int(rng.integers(len(names)))]
            if name == last:
                continue
            if want_absolute:  # stay in the object's cell of the orderings: a short hop
                angle, hop = rng.uniform(0, 2 * np.pi), rng.uniform(0.06, 0.16)
                to = layout[name] + hop * np.array([np.cos(angle), np.sin(angle)])
                if not area.admits(to):
                    continue
            else:
                to = _sample_point(rng, area)
            if np.linalg.norm(to - layout[name]) < 0.06:
                continue
            after = dict(layout)
            after[name] = to
            if not area.clear_layout(after):
                continue
            same = orderings_equal(layout, after, ROBOT, area.margin_m)
            if want_absolute != same:
                continue
            if not want_absolute and _lateral_order(layout, area.margin_m) == \
                    _lateral_order(after, area.margin_m):
                continue  # a relational move swaps some left/right order, as in Figure 9
            break
        else:
            raise _NoMove()
        layout = after
        last = name
        moves.append((name, (float(to[0]), float(to[1])), "absolute" if same else "relational"))
        steps += [{"action": "pick", "object": name},
                  {"action": "place", "position_m": [float(to[0]), float(to[1])]},
                  {"action": "rest"}, {"action": "pause", "duration_s": hold_s}]
    return PlannedTask(initial, tuple(moves), tuple(steps))


def _lateral_order(layout: dict[str, np.ndarray], margin_m: float) -> dict:
    return {k: v for k, v in ordering_slots(layout, ROBOT, margin_m).items()
            if k[0] == "lateral"}
