"""What a task point asks of the robot's objects and whether a layout of them gives it: the
*slots* of `relations.ordering_slots` (each pair's left/right and near/far sign, each triple's
between-ness) that one viewer's relations state, judged from the robot's own viewpoint; the
demonstrated displacement carried into the robot's frame; which of the robot's objects is which
described one. Plain numpy, no world."""

from __future__ import annotations

import itertools

import numpy as np

from devstages.imitation.relations import (BEHIND, BETWEEN, IN_FRONT_OF, LEFT_OF, RIGHT_OF,
                                           Viewer, between_answer, order_answer,
                                           slots_from_coordinates)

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
