"""The experimenter's set-up of an `imitate_task` task: the robot's objects laid out on its side
of the table so that the demonstration's first key point holds (random otherwise, clear of the
hand's way in to each), the other objects hidden, the robot at home, the demonstrator ending
its turn."""

from __future__ import annotations

import numpy as np

from devstages.imitation.placement import Region, sample_layout, stated
from devstages.stages.imitate_task.turns import turn_script


def lay_out(rng, names: list[str], wanted: dict, region: Region, rule_sets) -> dict:
    """name -> (x, y) in the robot's frame under the roomiest of `rule_sets` that has a layout;
    in each, the side-by-side pairs too, else only the stated relations (a pair left side by
    side must otherwise stand one behind the other on the robot's 9 cm deep side, in the hand's
    way in). ValueError when no rule set has one."""
    for rules in rule_sets:
        for slots in (wanted, stated(wanted)):
            try:
                return sample_layout(rng, names, slots, region, rules)
            except ValueError:
                pass
    raise ValueError("no layout of the robot's region makes the first key point hold: "
                     "widen region_x_m / region_y_m")


def setup_trial(world, params, names: list[str], layout: dict, colours: dict[str, str],
                rng) -> dict:
    """Puts the objects `names` (of `colours`: name -> colour) where `layout` says, at a random
    yaw, hides the rest, sends the robot home and, with turn_taking, the demonstrator through
    its end of turn; name -> the scene's object, in the order of `names`."""
    experimenter = world.experimenter
    scene = {}
    for n in names:
        scene[n] = next(o for o in experimenter.object_names()
                        if experimenter.object_spec(o).colour == colours[n]
                        and not experimenter.object_spec(o).kinematic)
    for other in experimenter.object_names():
        if other not in scene.values():
            experimenter.hide(other)
    for group, q in world.home().items():
        world.set_joints(group, q)
    world.set_joints("arm", np.array(params.arm_rest_rad))
    for n, xy in layout.items():
        experimenter.place(scene[n], experimenter.resting_position_m(
            scene[n], float(xy[0]), float(xy[1])), yaw_rad=float(rng.uniform(0, np.pi / 2)))
    world.step(30)
    if params.turn_taking:
        d = world.demonstrator
        d.stop()
        d.play(turn_script(world.scene.demonstrator.rest_hand_m, 0.5, 0.15))
    return scene
