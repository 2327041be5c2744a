"""The grasp reflex feels a touch that lasts one physics step: a light ball the palm meets is
kicked away within a couple of steps, so the touch sensors are read after every step of a
reflex movement, not every few (noisiest seed 0: a 4 N palm touch for one step, missed, and
the ball rolled 25 cm off while the servo went on to where it had been)."""

from types import SimpleNamespace

import numpy as np

from devstages.grasping.bench import GraspBench
from devstages.grasping.servo import VisualServo
from devstages.stages.visual_grasp.params import VisualGraspParams


class BriefTouchWorld:
    """A world whose palm sensor fires on one physics step only (then the ball is gone)."""

    dt_s = 1.0 / 240.0

    def __init__(self, touch_on_step: int) -> None:
        self.steps = 0
        self.touch_on_step = touch_on_step
        self.commands: list[np.ndarray] = []

    def step(self, n: int = 1) -> None:
        self.steps += int(n)

    def touch(self) -> dict[str, float]:
        force = 4.0 if self.steps == self.touch_on_step else 0.0
        return {"palm": force, "fingers": 0.0, "thumb": 0.0}

    def command_joints(self, group: str, q) -> None:
        self.commands.append(np.asarray(q, dtype=float))

    def read_joints(self, group: str) -> np.ndarray:
        return np.full(6, 0.5)

    def read_joint_velocities(self, group: str) -> np.ndarray:
        return np.ones(6)  # still moving: only a touch ends the move


def _bench(world) -> GraspBench:
    bench = GraspBench.__new__(GraspBench)  # no world set-up: only the stepping is tested
    bench.p = VisualGraspParams()
    bench.physics_steps = 0
    bench.family = SimpleNamespace(posture=lambda servo: np.zeros(6))
    return bench


def test_step_feeling_stops_on_the_step_the_touch_fires():
    world = BriefTouchWorld(touch_on_step=3)
    bench = _bench(world)
    assert bench.step_feeling(world, 6) is True
    assert world.steps == 3 and bench.physics_steps == 3  # stopped at once, not after 6
    quiet = BriefTouchWorld(touch_on_step=-1)
    bench = _bench(quiet)
    assert bench.step_feeling(quiet, 6) is False and quiet.steps == 6


def test_a_servo_move_feels_a_one_step_touch_and_holds_the_arm():
    world = BriefTouchWorld(touch_on_step=9)  # between two 6-step reads
    bench = _bench(world)
    servo = VisualServo(bench.p, bench, memory=None)
    hit, when = servo._move(SimpleNamespace(world=world), np.zeros(3))
    assert hit and when == 9 and world.steps == 9
    assert np.allclose(world.commands[-1], world.read_joints("arm"))  # the arm holds there
