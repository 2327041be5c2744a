"""The experimenter's set-up of an `imitate_task` task: the demonstration's objects laid out on
the robot's side of the table so that the relations the demonstrator truly started from hold,
by the experimenter's own rules (not the robot's keep-out: the robot must cope with the layout
it is given), the other objects hidden, the robot at home, the demonstrator ending its turn.

The experimenter's rules: the rectangle `layout_x_m` x `layout_y_m` (a fixed part of the
robot's side within its arm's reach, not the cells the robot's own arm model solves), object
centres at least `layout_spacing_m` apart (as the demonstrator's own layouts are), every stated
relation (of `relation_kinds`) at least `layout_band_m` clear of the relation margin (a relation
is a fact of the layout, not a coin toss). When the demonstration's first step is absolute, the
layout leaves the moved object room for the demonstrated displacement (its end inside the
robot's side `region_x_m` x `region_y_m`, as far from the others), so the step can be done at
all."""

from __future__ import annotations

import numpy as np

from devstages.imitation.demo_truth import demonstrated_displacement, true_slots
from devstages.imitation.placement import PlanRules, Region, sample_layout, stated
from devstages.imitation.task_description import ABSOLUTE
from devstages.stages.imitate_task.turns import turn_script

ROOM_DRAWS = 60  # layouts drawn in search of one with room for a first absolute step


def setup_trial_layout(rng, truth: dict, params) -> dict:
    """Scene object name -> (x, y) in the robot's frame (see the module's rules); ValueError
    when no layout of the rectangle holds the true first state."""
    names = [o["name"] for o in truth["objects"]]
    kinds = tuple(params.relation_kinds)
    wanted = {k: v for k, v in stated(true_slots(truth, 0)).items() if k[0] in kinds}
    area = Region(tuple(params.layout_x_m), tuple(params.layout_y_m), params.grid_m)
    side = Region(tuple(params.region_x_m), tuple(params.region_y_m), params.grid_m)
    rules = PlanRules(margin_m=truth["margin_m"], band_m=params.layout_band_m,
                      min_distance_m=params.layout_spacing_m, kinds=kinds)
    first = truth["states"][1] if len(truth["states"]) > 1 else None
    movers = first["moved"] if first is not None and first["step"] == ABSOLUTE else []
    layout = None
    for _ in range(ROOM_DRAWS if movers else 1):
        try:
            draw = sample_layout(rng, names, wanted, area, rules)
        except ValueError:
            break
        layout = layout or draw
        if all(_room_for(draw, m, draw[m] + demonstrated_displacement(truth, 1, m), side,
                         params.layout_spacing_m) for m in movers if m in draw):
            return draw
    if layout is None:
        raise ValueError("no layout of the robot's side of the table holds the demonstration's "
                         "first state: widen layout_x_m / layout_y_m")
    return layout


def _room_for(layout: dict, name: str, end_xy, region: Region, spacing_m: float) -> bool:
    return region.contains(end_xy) and all(
        np.linalg.norm(np.asarray(end_xy) - xy) >= spacing_m
        for n, xy in layout.items() if n != name)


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
