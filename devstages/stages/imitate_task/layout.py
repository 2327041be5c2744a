"""The experimenter's set-up of an `imitate_task` task: the demonstration's objects laid out on
the robot's side of the table so that the relations the demonstrator truly started from hold,
by the experimenter's own rules (not the robot's keep-out: the robot must cope with the layout
it is given), the other objects hidden, the robot at home, the demonstrator ending its turn.

The experimenter's rules: the rectangle `layout_x_m` x `layout_y_m` (a fixed part of the
robot's side within its arm's reach, not the cells the robot's own arm model solves), object
centres at least `layout_spacing_m` apart (as the demonstrator's own layouts are), every stated
relation (of `relation_kinds`) at least `layout_band_m` clear of the relation margin (a relation
is a fact of the layout, not a coin toss). When the demonstration's first step is absolute, the
layout leaves the moved object room for the demonstrated displacement, so the step can be done
at all: its end on the part of the robot's side its arm reaches (`reach`: the cells of the
robot's reachable region; without it the rectangle `region_x_m` x `region_y_m`), as far from
the others, with the relations the demonstrator truly produced holding there. A hop of 6-16 cm
seldom fits the rectangle's 7 cm depth beside two neighbours 9 cm away: when no draw of the
rectangle has room, the experimenter lays the first state out over the whole reach (a task the
imitator's workspace affords, not one it cannot do at all)."""

from __future__ import annotations

import numpy as np

from devstages.imitation.demo_truth import demonstrated_displacement, true_slots
from devstages.imitation.placement import PlanRules, Region, sample_layout, stated
from devstages.imitation.slots import _checks, _holds_xy
from devstages.imitation.task_description import ABSOLUTE
from devstages.stages.imitate_task.turns import turn_script

ROOM_DRAWS = 400  # layouts drawn (per area) in search of one with room for a first absolute step


def setup_trial_layout(rng, truth: dict, params, reach: Region | None = None) -> dict:
    """Scene object name -> (x, y) in the robot's frame (see the module's rules); ValueError
    when no layout of the rectangle holds the true first state."""
    names = [o["name"] for o in truth["objects"]]
    kinds = tuple(params.relation_kinds)
    wanted = {k: v for k, v in stated(true_slots(truth, 0)).items() if k[0] in kinds}
    area = Region(tuple(params.layout_x_m), tuple(params.layout_y_m), params.grid_m)
    side = reach if reach is not None else \
        Region(tuple(params.region_x_m), tuple(params.region_y_m), params.grid_m)
    rules = PlanRules(margin_m=truth["margin_m"], band_m=params.layout_band_m,
                      min_distance_m=params.layout_spacing_m, kinds=kinds)
    first = truth["states"][1] if len(truth["states"]) > 1 else None
    movers = first["moved"] if first is not None and first["step"] == ABSOLUTE else []
    if not movers:
        return _draw(rng, names, wanted, area, rules)
    room = _RoomTest(truth, movers, side, rules)
    layout = None
    for where in (area, side):
        for _ in range(ROOM_DRAWS):
            try:
                draw = sample_layout(rng, names, wanted, where, rules)
            except ValueError:
                break
            layout = layout or draw
            if room(draw):
                return draw
    if layout is None:
        raise ValueError(NO_LAYOUT)
    return layout


NO_LAYOUT = ("no layout of the robot's side of the table holds the demonstration's first "
             "state: widen layout_x_m / layout_y_m")


def _draw(rng, names, wanted, area: Region, rules: PlanRules) -> dict:
    try:
        return sample_layout(rng, names, wanted, area, rules)
    except ValueError:
        raise ValueError(NO_LAYOUT) from None


class _RoomTest:
    """Whether a layout of the first state leaves each mover of a first absolute step room for
    its true demonstrated displacement: the end on `side`, `rules.min_distance_m` from the
    others, and the true second state's relations holding with the moved objects there."""

    def __init__(self, truth: dict, movers, side: Region, rules: PlanRules) -> None:
        self.moves = {m: demonstrated_displacement(truth, 1, m) for m in movers}
        self.cells, self.rules = side.grid(), rules
        after = {k: v for k, v in stated(true_slots(truth, 1)).items() if k[0] in rules.kinds}
        self.checks = _checks(after, rules.kinds)
        self.reach_m = 0.75 * side.grid_m * np.sqrt(2.0)

    def __call__(self, layout: dict) -> bool:
        xy = {n: (float(p[0]), float(p[1])) for n, p in layout.items()}
        for m, d in self.moves.items():
            if m not in layout:
                continue
            end = np.asarray(layout[m], float) + d
            if np.min(np.sum((self.cells - end) ** 2, axis=1)) > self.reach_m ** 2:
                return False
            if any(np.linalg.norm(end - np.asarray(q)) < self.rules.min_distance_m
                   for n, q in layout.items() if n != m):
                return False
            xy[m] = (float(end[0]), float(end[1]))
        return _holds_xy(xy, self.checks, self.rules.margin_m, self.rules.band_m)


def setup_trial(world, params, layout: dict, rng) -> None:
    """Puts the objects of `layout` (scene name -> (x, y)) there at a random yaw, hides every
    other object, sends the robot home and, with turn_taking, the demonstrator through its end
    of turn."""
    experimenter = world.experimenter
    for other in experimenter.object_names():
        if other not in layout:
            experimenter.hide(other)
    for group, q in world.home().items():
        world.set_joints(group, q)
    world.set_joints("arm", np.array(params.arm_rest_rad))
    for n, xy in layout.items():
        experimenter.place(n, experimenter.resting_position_m(n, float(xy[0]), float(xy[1])),
                           yaw_rad=float(rng.uniform(0, np.pi / 2)))
    world.step(30)
    if params.turn_taking:
        d = world.demonstrator
        d.stop()
        d.play(turn_script(world.scene.demonstrator.rest_hand_m, 0.5, 0.15))
