"""A contract test over every registered stage: defaults construct, declared metrics come back as
numbers, declared products are provided, and the same seed gives the same metrics and products.

A new stage must add a tiny configuration here (the test fails until it does)."""

import json
import math

import pytest

from devstages.config.dataclass_io import to_plain
from devstages.core.testing import run_single_stage
from devstages.stages.registry import STAGES, stage_class

HELD_TARGET = {"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.03,
               "kinematic": True, "on_table": False, "position_m": [0.4, 0.0, 0.8]}
SMALL_IMAGES = {"width_px": 64, "height_px": 48}
TINY = {
    # each with a gate that always passes: this test checks the contract, not performance
    "vergence": dict(params={"trials": 2, "pursuit_steps": 8},
                     scene={"image": SMALL_IMAGES, "objects": [HELD_TARGET]},
                     gate={"trials": {"min": 0}}),
    "arm_head_map": dict(params={"samples": 25, "test_targets": 4, "test_postures": 4,
                                 "curve_samples": [10, 25]},
                         scene={"image": SMALL_IMAGES, "objects": [HELD_TARGET]},
                         gate={"samples": {"min": 0}}),
    "reaching_study": dict(robot="hoap2_arm", scene={"table": False, "objects": []},
                           params={"max_steps": 60, "go_compare_ramp_steps": 0,
                                   "movement_sets": [{"name": "centre", "movements": 1},
                                                     {"name": "boundary", "movements": 1}],
                                   "grid_movements": 0, "switch_trials": 0},
                           gate={"control_dt_ms": {"min": 0}}),
    # full-size eyes: the objects are a few pixels wide at 64x48
    "observe_task": dict(params={"demonstrations": 1, "moves": 1},
                         scene={"demonstrator": {}, "objects": [
                             {"name": "red_ball", "shape": "sphere", "colour": "red",
                              "size_m": 0.05, "position_m": [0.3, -0.12, 0.0]},
                             {"name": "green_block", "shape": "box", "colour": "green",
                              "size_m": 0.04, "position_m": [0.38, 0.02, 0.0]}]},
                         gate={"demonstrations": {"min": 0}}),
}


def test_every_registered_stage_has_a_tiny_config():
    assert set(TINY) == set(STAGES)


@pytest.mark.parametrize("name", sorted(STAGES))
def test_defaults_construct_and_declare_gated_metrics(name):
    cls = stage_class(name)
    params = cls.Params()
    metrics = set(cls.metric_names(params))
    assert metrics and set(cls.default_gate) <= metrics
    assert json.dumps(to_plain(params))  # every default is plain data (it goes into config.yaml)


def _product_bytes(result, name):
    return (result.out_dir / result.summary["stages"][0]["products"][name]).read_bytes()


@pytest.mark.parametrize("name", sorted(TINY))
def test_stage_contract_and_same_seed_twice(name, tmp_path):
    cls = stage_class(name)
    tiny = TINY[name]
    runs = [run_single_stage(name, tiny["params"], robot=tiny.get("robot", "baltazar"),
                             scene=tiny["scene"], seed=11, out_dir=tmp_path / f"r{i}",
                             gate=tiny["gate"]) for i in range(2)]
    first, second = runs
    declared = cls.metric_names(_params(cls, tiny["params"]))
    for metric in declared:
        value = first.metrics[metric]
        assert isinstance(value, float) and math.isfinite(value), (metric, value)
    assert set(first.products) == set(cls.provides)
    assert first.metrics == second.metrics
    for product in cls.provides:
        assert _product_bytes(first, product) == _product_bytes(second, product)


def _params(cls, overrides):
    from devstages.config.dataclass_io import build

    return build(cls.Params, overrides, ("params",), lambda path: "test")
