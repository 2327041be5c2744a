"""A contract test over every registered stage: defaults construct, declared metrics come back as
numbers, declared products are provided, the same seed gives the same metrics and products, and
every message of the run's log is valid under its topic's declared schema (one channel a topic).

A new stage must add a tiny configuration here (the test fails until it does)."""

import pytest

from devstages.record.validate import validate_log
from devstages.stages.registry import STAGES, stage_class
from devstages.testing import check_stage, contract_problems
from near_space_helpers import synthetic_arm_head_map

HELD_TARGET = {"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.03,
               "kinematic": True, "on_table": False, "position_m": [0.4, 0.0, 0.8]}
SMALL_IMAGES = {"width_px": 64, "height_px": 48}
GRASP_BALL = {"name": "ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
              "position_m": [0.3, -0.15, 0.0]}


def _grasp_products():
    from devstages.bench.world_awareness import kinematic_arm_head_map

    return {"arm_head_map": kinematic_arm_head_map(samples=300)}


TINY = {
    # each with a gate that always passes: this test checks the contract, not performance
    "vergence": dict(params={"trials": 2, "pursuit_steps": 8},
                     scene={"image": SMALL_IMAGES, "objects": [HELD_TARGET]},
                     gate={"trials": {"min": 0}}),
    "arm_head_map": dict(params={"samples": 25, "test_targets": 4, "test_postures": 4,
                                 "curve_samples": [10, 25]},
                         scene={"image": SMALL_IMAGES, "objects": [HELD_TARGET]},
                         gate={"samples": {"min": 0}}),
    "near_space_map": dict(params={"scenes": 1, "objects_per_scene": [2, 2]},
                           scene={"image": SMALL_IMAGES, "objects": [
                               {"name": "ball", "shape": "sphere", "colour": "red",
                                "size_m": 0.05, "position_m": [0.3, -0.05, 0.0]},
                               {"name": "block", "shape": "box", "colour": "green",
                                "size_m": 0.04, "position_m": [0.38, 0.05, 0.0]}]},
                           products=lambda: {"arm_head_map": synthetic_arm_head_map(60)},
                           gate={"scenes": {"min": 0}}),
    "reaching_study": dict(robot="hoap2_arm", scene={"table": False, "objects": []},
                           params={"max_steps": 60, "go_compare_ramp_steps": 0,
                                   "movement_sets": [{"name": "centre", "movements": 1},
                                                     {"name": "boundary", "movements": 1}],
                                   "grid_movements": 0, "switch_trials": 0},
                           gate={"control_dt_ms": {"min": 0}}),
    "imitate_reach": dict(params={"rounds": 1, "reach_timeout_s": 1.5},
                          scene={"image": SMALL_IMAGES, "demonstrator": {
                              "shoulder_m": [0.80, 0.0, 0.85], "rest_hand_m": [0.62, 0.0, 0.72]},
                              "objects": [
                                  {"name": "red_ball", "colour": "red", "position_m": [0.3, 0, 0]},
                                  {"name": "green_block", "shape": "box", "colour": "green",
                                   "position_m": [0.35, -0.1, 0]},
                                  {"name": "blue_cylinder", "shape": "cylinder",
                                   "colour": "blue", "position_m": [0.35, 0.1, 0]}]},
                          gate={"rounds": {"min": 0}}),
    # world awareness: a kinematic arm-head map stands in for the babbled one
    "reach": dict(params={"trials": 2},
                  scene={"image": SMALL_IMAGES, "objects": [GRASP_BALL]},
                  gate={"trials": {"min": 0}}, products=_grasp_products),
    "visual_grasp": dict(params={"trials": 2, "align_tolerance_px": 1.0, "memory_radius": 1.0,
                                 "heldout_placements": 0},
                         scene={"image": SMALL_IMAGES, "objects": [GRASP_BALL]},
                         gate={"trials": {"min": 0}}, products=_grasp_products),
    # full-size eyes: the objects are a few pixels wide at 64x48
    "observe_task": dict(params={"demonstrations": 1, "moves": 1},
                         scene={"demonstrator": {}, "objects": [
                             {"name": "red_ball", "shape": "sphere", "colour": "red",
                              "size_m": 0.05, "position_m": [0.3, -0.12, 0.0]},
                             {"name": "green_block", "shape": "box", "colour": "green",
                              "size_m": 0.04, "position_m": [0.38, 0.02, 0.0]}]},
                         gate={"demonstrations": {"min": 0}}),
    # a scripted task description (a swap and an absolute move) and the kinematic arm-head map
    "imitate_task": dict(params={"tasks": 1},
                         scene={"demonstrator": {"shoulder_m": [0.80, 0.0, 0.85],
                                                 "rest_hand_m": [0.62, 0.0, 0.72]},
                                "objects": [
                                    {"name": "red_ball", "shape": "sphere", "colour": "red",
                                     "size_m": 0.05, "position_m": [0.3, -0.12, 0.0]},
                                    {"name": "green_block", "shape": "box", "colour": "green",
                                     "size_m": 0.04, "position_m": [0.3, -0.22, 0.0]},
                                    {"name": "blue_cylinder", "shape": "cylinder",
                                     "colour": "blue", "size_m": 0.04, "height_m": 0.06,
                                     "position_m": [0.26, -0.05, 0.0]}]},
                         products=lambda: {**_grasp_products(), "task_description": __import__(
                             "devstages.bench.task_imitation", fromlist=["x"]
                         ).scripted_description()},
                         gate={"tasks": {"min": 0}}),
}


def test_every_registered_stage_has_a_tiny_config():
    assert set(TINY) == set(STAGES)


@pytest.mark.parametrize("name", sorted(STAGES))
def test_defaults_construct_and_declare_gated_metrics(name):
    assert contract_problems(stage_class(name)) == []


@pytest.mark.parametrize("name", sorted(TINY))
def test_stage_contract_and_same_seed_twice(name, tmp_path):
    """devstages.testing.check_stage, as a lab tests its own stage: metrics declared and finite,
    the declared products provided, of their registered types and reloadable, and the same
    seed twice gives the same metrics and product files."""
    tiny = TINY[name]
    products = tiny["products"]() if "products" in tiny else None  # earlier stages' products
    check = check_stage(name, tmp_path, tiny["params"], robot=tiny.get("robot", "baltazar"),
                        scene=tiny["scene"], seed=11, gate=tiny["gate"], products=products)
    assert set(check.runs[0].products) == set(stage_class(name).provides)
    log = validate_log(check.runs[0].out_dir / "run.mcap")  # jsonschema, as check_stage does
    assert log.ok, log.problems
    assert set(log.channels.values()) == {1}
    own = [t for t in log.channels if t.startswith(f"/{name}/") and t != f"/{name}/metrics"]
    assert sum(log.messages[t] for t in own) > 0  # the stage's own signals were checked too
