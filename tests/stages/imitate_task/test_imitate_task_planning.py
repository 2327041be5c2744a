"""imitate_task's planning of absolute steps: the demonstrated place itself, and a check no
finer than its own eyes."""

import numpy as np

from devstages.imitation.placement import Region
from devstages.stages.imitate_task.keepout import KeepOut
from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.planning import StepPlanner
from devstages.stages.imitate_task.precision import SPREAD_AFTER, EyePrecision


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


def test_the_absolute_check_is_no_finer_than_the_robots_own_looks():
    eyes = EyePrecision(0.01)
    assert eyes.check_m() == 0.01
    rng = np.random.default_rng(1)
    for _ in range(SPREAD_AFTER):  # clean eyes: 2 mm between looks
        a = {"A": rng.uniform(0, 1, 2)}
        eyes.record(a, {"A": a["A"] + [0.002, 0.0]}, {"A"})
    assert eyes.check_m() == 0.01
    noisy = EyePrecision(0.01)
    for _ in range(SPREAD_AFTER):  # 1 cm between looks; moved objects are not counted
        a = {"A": rng.uniform(0, 1, 2), "B": rng.uniform(0, 1, 2)}
        noisy.record(a, {"A": a["A"] + [0.0, 0.01], "B": a["B"] + 0.1}, {"A"})
    assert abs(noisy.check_m() - 0.021) < 1e-9
