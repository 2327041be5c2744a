"""What can roll rolls against the same resistance: a cylinder knocked onto its side stops like
the ball does (with none, a toppled cylinder rolled off the table and 8 m across the floor)."""

import numpy as np
import pybullet
import pytest

from devstages.sim.scene_builder import DrawnLast, add_floor, add_object
from devstages.sim.scene_config import ObjectConfig


def _rolled_m(spec: ObjectConfig, lying: bool) -> float:
    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
        bullet = _Client(client)
        add_floor(bullet, DrawnLast())
        radius = spec.size_m / 2
        body = add_object(bullet, spec, [0.0, 0.0, radius])
        if lying:  # on its side, its axis along y: it rolls along x
            pybullet.resetBasePositionAndOrientation(
                body, [0.0, 0.0, radius], pybullet.getQuaternionFromEuler([np.pi / 2, 0, 0]),
                physicsClientId=client)
        # pushed: 0.3 m/s along x, rolling without slipping
        pybullet.resetBaseVelocity(body, [0.3, 0.0, 0.0], [0.0, 0.3 / radius, 0.0],
                                   physicsClientId=client)
        for _ in range(240 * 4):
            pybullet.stepSimulation(physicsClientId=client)
        return float(pybullet.getBasePositionAndOrientation(body, physicsClientId=client)[0][0])
    finally:
        pybullet.disconnect(client)


class _Client:
    """pybullet's module functions bound to one physics client (what the world layer passes)."""

    def __init__(self, client: int) -> None:
        self._client = client

    def __getattr__(self, name):
        attr = getattr(pybullet, name)
        if callable(attr):
            return lambda *a, **k: attr(*a, physicsClientId=self._client, **k)
        return attr


@pytest.mark.parametrize("spec, lying", [
    (ObjectConfig(name="ball", shape="sphere", size_m=0.05), False),
    (ObjectConfig(name="can", shape="cylinder", size_m=0.04, height_m=0.06), True)])
def test_a_pushed_toy_rolls_a_little_and_stops(spec, lying):
    rolled = _rolled_m(spec, lying)
    assert 0.02 < rolled < 0.6   # it rolls, then stops: not off the table and across the room
