"""The planner's fast paths (plain-float layouts, the keep-out's answers kept by position, only
the wanted slots judged) give the answers of the plain computation: `plan_step` and
`sample_layout` as they were written before, on random layouts, task points and keep-outs."""

import itertools

import numpy as np
import pytest

from devstages.imitation import placement
from devstages.imitation.placement import (Clearance, PlanRules, Region, _clear, _coarse,
                                           _feasible_order, plan_step, reproduced,
                                           sample_layout, target_slots)
from devstages.imitation.relations import BETWEEN, LEFT_OF, RIGHT_OF

NAMES = ["blue", "green", "red", "yellow"]


def _reference_plan_step(current, wanted, preferred, movers, region, rules, coarse_grid_m=0.02,
                         fixed=()):
    """plan_step before the fast paths (numpy layouts, `_clear` and `reproduced` per cell)."""
    names = [n for n in sorted(current) if n not in fixed]
    movers = [m for m in movers if m not in fixed]
    order = list(dict.fromkeys([*movers, *names]))
    grid = region.grid()
    n_wanted = sum(1 for k in wanted if k[0] in rules.kinds)

    def ok(layout, moved):
        if not _clear(layout, rules, moved):
            return False
        right, _ = reproduced(layout, wanted, rules.kinds, rules.margin_m, rules.band_m)
        return right == n_wanted

    def cost(layout, moved):
        return float(sum(np.linalg.norm(layout[m] - preferred.get(m, current[m])) for m in moved))

    groups = [list(movers)] if movers else []
    groups += [[n] for n in order if [n] not in groups]
    groups += [list(pair) for pair in itertools.combinations(order, 2) if list(pair) not in groups]
    for group in groups:
        if len(group) > 2:
            continue
        cells = grid if len(group) == 1 else _coarse(grid, coarse_grid_m)
        best, best_cost = None, np.inf
        for combo in itertools.product(cells, repeat=len(group)):
            layout = {n: np.asarray(p, float) for n, p in current.items()}
            for name, cell in zip(group, combo):
                layout[name] = np.asarray(cell, float)
            if not ok(layout, group):
                continue
            c = cost(layout, group)
            if c >= best_cost:
                continue
            order = _feasible_order(current, layout, group, rules)
            if order is not None:
                best, best_cost = {n: layout[n] for n in order}, c
        if best is not None:
            return best
    return None


def _partial_ok(layout, wanted, rules):
    """The wanted slots among the objects placed so far hold clearly (as sample_layout asked)."""
    placed = set(layout)
    sub = {k: v for k, v in wanted.items() if set(k[1:]) <= placed}
    right, judged = reproduced(layout, sub, rules.kinds, rules.margin_m, rules.band_m)
    return right == judged


def _reference_sample_layout(rng, names, wanted, region, rules, restarts=300):
    cells = region.grid()
    for _ in range(restarts):
        layout = {}
        for n in rng.permutation(sorted(names)):
            placed = None
            for i in rng.permutation(len(cells)):
                trial = {**layout, str(n): cells[i]}
                if _clear(trial, rules, [str(n)]) and _partial_ok(trial, wanted, rules):
                    placed = cells[i]
                    break
            if placed is None:
                break
            layout[str(n)] = np.array(placed, float)
        if len(layout) == len(names):
            return layout
    raise ValueError("no layout")


def _random_case(rng):
    names = NAMES[:int(rng.integers(2, 5))]
    relations = []
    for a, b in itertools.combinations(names, 2):
        pick = rng.integers(3)
        if pick < 2:
            relations.append((a, (LEFT_OF, RIGHT_OF)[pick], b))
    if len(names) >= 3 and rng.uniform() < 0.5:
        relations.append((names[0], BETWEEN, names[1], names[2]))
    wanted = target_slots(relations, names)
    region = Region((0.24, 0.34), (-0.28, -0.10), 0.01)
    cells = region.grid()
    if rng.uniform() < 0.5:  # the reachable cells only
        cells = cells[rng.uniform(size=len(cells)) < 0.8]
        region = Region(region.x_m, region.y_m, region.grid_m, tuple(map(tuple, cells)))
    nodes = tuple((float(x), float(y), float(rng.uniform(-0.8, 0.8)))
                  for x, y in itertools.product(np.arange(0.22, 0.37, 0.02),
                                                np.arange(-0.30, -0.07, 0.02))
                  if rng.uniform() < 0.9)
    clearance = None if rng.uniform() < 0.2 else Clearance(
        side_m=rng.uniform(0.03, 0.09), ahead_m=rng.uniform(0.02, 0.06),
        near_behind_m=rng.uniform(0.02, 0.07), trail_m=rng.uniform(0.07, 0.17),
        trail_side_m=rng.uniform(0.02, 0.06), yaw_nodes=nodes)
    pick = None if rng.uniform() < 0.5 else clearance
    kinds = ("lateral", "between") if rng.uniform() < 0.7 else ("lateral", "depth", "between")
    rules = PlanRules(band_m=float(rng.choice([0.0, 0.012])), min_distance_m=0.06,
                      kinds=kinds, clearance=clearance, pick_clearance=pick)
    return names, wanted, region, rules


def _same(a, b):
    if a is None or b is None:
        return a is None and b is None
    return list(a) == list(b) and all(np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes()
                                      for k in a)


def test_plan_step_and_sample_layout_answer_as_the_plain_computation():
    rng = np.random.default_rng(7)
    planned = sampled = 0
    for case in range(300):
        names, wanted, region, rules = _random_case(rng)
        seed = int(rng.integers(1 << 30))
        try:
            want = _reference_sample_layout(np.random.default_rng(seed), names, wanted, region,
                                            rules, restarts=5)
        except ValueError:
            with pytest.raises(ValueError):
                sample_layout(np.random.default_rng(seed), names, wanted, region, rules,
                              restarts=5)
            continue
        got = sample_layout(np.random.default_rng(seed), names, wanted, region, rules,
                            restarts=5)
        assert _same(got, want), case
        sampled += 1
        if case % 3:
            continue
        # a new task point from this layout: other relations, some objects to move
        _, other, _, _ = _random_case(np.random.default_rng(seed))
        other = {k: v for k, v in other.items() if set(k[1:]) <= set(names)} or wanted
        movers = [n for n in names if rng.uniform() < 0.4]
        preferred = {m: got[m] + rng.normal(0, 0.03, 2) for m in movers}
        fixed = tuple(n for n in names if n not in movers and rng.uniform() < 0.2)
        want_plan = _reference_plan_step(got, other, preferred, movers, region, rules,
                                         fixed=fixed)
        assert _same(plan_step(got, other, preferred, movers, region, rules, fixed=fixed),
                     want_plan), case
        planned += want_plan is not None
    assert sampled > 80 and planned > 10, (sampled, planned)


def test_a_slot_no_layout_shows_is_never_judged_right_on_the_fast_path():
    xy = {"a": (0.3, -0.1), "b": (0.3, -0.2)}
    layout = {n: np.array(p) for n, p in xy.items()}
    for wanted in ({("lateral", "b", "a"): "-"}, {("between", "a", "b", "b"): "no"},
                   {("lateral", "a", "c"): "+"}, {("lateral", "a", "b"): "+"}):
        right, judged = reproduced(layout, wanted, ("lateral", "between"), 0.03)
        checks = placement._checks(wanted, ("lateral", "between"))
        assert placement._holds_xy(xy, checks, 0.03, 0.0) == (right == judged)
