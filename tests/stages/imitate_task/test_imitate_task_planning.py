"""imitate_task's planning of absolute steps: the demonstrated place itself."""

import numpy as np

from devstages.imitation.placement import Region
from devstages.stages.imitate_task.keepout import KeepOut
from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.planning import StepPlanner


def test_an_absolute_plan_puts_the_object_on_the_demonstrated_place_not_the_nearest_cell():
    """The demonstrated place lies between the 1 cm grid's cells (up to 0.7 cm from the
    nearest): an absolute step, judged to 2 cm, cannot afford that on top of its other errors."""
    params = ImitateTaskParams()
    region = Region((0.25, 0.34), (-0.34, -0.02))
    planner = StepPlanner(params, region, KeepOut(params, ((0.3, -0.2, 0.3),)))
    own = {"A": np.array([0.30, -0.30]), "B": np.array([0.27, -0.05])}
    preferred = {"A": np.array([0.3046, -0.2153])}
    wanted = {("lateral", "A", "B"): "-"}
    plan = planner.plan(own, wanted, wanted, preferred, ["A"], np.random.default_rng(0), ("B",))
    assert set(plan) == {"A"}
    assert np.allclose(plan["A"], preferred["A"], atol=1e-9)
    # off the region (beyond its last cell): the nearest cell instead
    far = {"A": np.array([0.3046, -0.3853])}
    plan = planner.plan(own, wanted, wanted, far, ["A"], np.random.default_rng(0), ("B",))
    assert region.contains(plan["A"]) and np.allclose(plan["A"], [0.30, -0.34])
