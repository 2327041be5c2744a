"""Putting a held object down (the other half of pick and place, for `imitate_task`).

The object is held by contact and friction (the reflex grasp); placing is the reverse: carry it
above the goal, lower it until it stands on the table, open the hand, and back the hand out
along its own axis and up, so the jaws do not drag it along. Nothing is welded or released by
the world: if the object stays, friction and gravity keep it there.

Where the palm must go: the object sits in the hand at some offset from the palm centre (where
the touch stopped the approach). The robot remembers that offset in the hand's own frame at the
grasp (its estimate of the object's centre against its own arm model's palm), and puts the palm
where the goal minus the offset (turned with the hand at the goal posture) is. All in the
robot's own model frame: its kinematic error enters the same way at the grasp and at the place,
so most of it cancels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlaceParams:
    carry_up_m: float = 0.06       # the object is carried this far above its resting height
    drop_m: float = 0.006          # the object is let go this far above its resting height (a
    #                                lower aim pressed tall objects into the table: they tipped)
    retract_m: float = 0.03        # back along the hand axis after opening (off the object)
    retract_up_m: float = 0.08     # then straight up, clear of the objects, before going to rest
    deep_retract_m: float = 0.04   # farther back when the palm still feels the object after
    #                                opening: it sits deep between the jaws, whose tips would
    #                                hook its top on the way up
    open_s: float = 0.35           # time for the jaws to open


def held_offset(hand_chain, q_arm, object_m) -> np.ndarray:
    """The object's centre in the palm's frame (own model) at posture q_arm."""
    pose = hand_chain.pose(q_arm)
    return pose[:3, :3].T @ (np.asarray(object_m, float) - pose[:3, 3])


def palm_goal(family, object_goal_m, offset_hand, servo_start, iterations: int = 3):
    """Servo-joint values putting the held object's centre at object_goal_m (the offset turns with
    the hand, so solve a few times)."""
    servo = np.asarray(servo_start, float)
    for _ in range(iterations):
        rot = family.hand_chain.pose(family.posture(servo))[:3, :3]
        servo, err = family.solve(np.asarray(object_goal_m, float) - rot @ offset_hand, servo)
    return servo, err


def place_held(ctx, bench, object_goal_m, offset_hand, params: PlaceParams = PlaceParams(),
               measure=None) -> dict:
    """Carry, lower, open, retract. `bench` is the grasp workbench (its family and VITE reach).
    Returns what the robot felt: whether the jaws still touched something after opening.
    `measure(phase)` (optional, the stage's metric hook) is called after each phase."""
    world, f = ctx.world, bench.family
    measure = measure or (lambda phase: None)
    goal = np.asarray(object_goal_m, float) + np.array([0.0, 0.0, params.drop_m])
    here = f.servo_of(world.read_joints("arm"))
    above, _ = palm_goal(f, goal + np.array([0.0, 0.0, params.carry_up_m]), offset_hand, here)
    bench.reach(ctx, f.posture(above))
    measure("carried")
    down, err = palm_goal(f, goal, offset_hand, above)
    bench.reach(ctx, f.posture(down))
    measure("lowered")
    world.command_joints("hand", world.groups["hand"].lower_rad)
    bench._step(world, int(round(params.open_s / world.dt_s)))
    measure("opened")
    felt = dict(world.touch())
    axis = f.approach_axis(down)
    retract_m = params.retract_m + (params.deep_retract_m if felt.get("palm", 0.0) > 0.0 else 0.0)
    back, _ = f.solve(f.hand_position(down) - retract_m * axis, down)
    bench.reach(ctx, f.posture(back))
    measure("backed")
    up, _ = f.solve(f.hand_position(back) + np.array([0.0, 0.0, params.retract_up_m]), back)
    bench.reach(ctx, f.posture(up))
    measure("retracted")
    return {"solve_error_m": float(err), "touch_after_open": felt}
