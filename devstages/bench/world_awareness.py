"""Bench figures for the world-awareness stages `reach` and `visual_grasp`: cost per trial (wall
and CPU), images and physics steps per trial, on the pathway's table scene with a kinematic
arm-head map (so the figures do not depend on babbling)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[2]
BALTAZAR = REPO_ROOT / "robots" / "baltazar"
# shoulder_flexion, shoulder_rotation, elbow ranges; abduction held; the wrist keeps palm pitch
TABLE_SYNERGY = {"lower": (0.3, -0.9, 0.8), "upper": (1.3, 0.3, 1.9), "abduction": 0.3,
                 "pitch": 1.9}
SCENE = {"table": True, "objects": [
    {"name": "red_ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
     "position_m": [0.3, -0.12, 0.0]},
    {"name": "green_block", "shape": "box", "colour": "green", "size_m": 0.04,
     "position_m": [0.38, 0.02, 0.0]},
    {"name": "blue_cylinder", "shape": "cylinder", "colour": "blue", "size_m": 0.04,
     "height_m": 0.06, "position_m": [0.34, 0.15, 0.0]}]}


def table_synergy(arm):
    """The 3-parameter synergy over the right half of the table (TABLE_SYNERGY) on the arm
    group `arm`: flexion, rotation and elbow span their ranges, the wrist keeps the palm's pitch."""
    from devstages.learning.arm_head_map import ArmSynergy

    names = arm.joint_names
    centre, matrix = np.zeros(len(names)), np.zeros((len(names), 3))
    centre[names.index("shoulder_abduction")] = TABLE_SYNERGY["abduction"]
    for k, joint in enumerate(("shoulder_flexion", "shoulder_rotation", "elbow")):
        i = names.index(joint)
        lo, hi = TABLE_SYNERGY["lower"][k], TABLE_SYNERGY["upper"][k]
        centre[i], matrix[i, k] = 0.5 * (lo + hi), 0.5 * (hi - lo)
    sf, el, w = (names.index(j) for j in ("shoulder_flexion", "elbow", "wrist_flexion"))
    centre[w] = TABLE_SYNERGY["pitch"] - centre[sf] - centre[el]
    matrix[w] = -(matrix[sf] + matrix[el])
    return ArmSynergy(names, centre, matrix, np.asarray(arm.lower_rad), np.asarray(arm.upper_rad))


def kinematic_arm_head_map(samples: int = 400, seed: int = 0):
    """An arm-head map filled from the robot's own chains as babbling would fill it (marker
    fixated from the home eye midpoint), over a synergy covering the right half of the table.
    For benches and tests only: a stage learns its map by babbling."""
    from devstages.learning.arm_head_map import ArmHeadMap, FixationFrame
    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    with World.open(SceneConfig(), BALTAZAR, seed=0) as world:
        synergy = table_synergy(world.groups["arm"])
        eyes = world.eye_poses()
        left, right = eyes["left"][:3, 3], eyes["right"][:3, 3]
        frame = FixationFrame(tuple(0.5 * (left + right)), float(np.linalg.norm(left - right)))
        out = ArmHeadMap(synergy, frame)
        marker = world.chain("hand_marker")
        q = synergy.posture(np.random.default_rng(seed).uniform(-1, 1, (samples, 3)))
        out.add(frame.coords(np.array([marker.position(qi) for qi in q])), q)
    return out


def _stage_cost(stage: str, trials: int, products: dict, gate: dict | None = None,
                **params) -> dict[str, float]:
    from devstages.testing import run_single_stage

    with tempfile.TemporaryDirectory(prefix=f"devstages-bench-{stage}-") as tmp:
        wall, cpu = time.perf_counter(), time.process_time()
        r = run_single_stage(stage, {"trials": trials, **params}, scene=SCENE,
                             out_dir=Path(tmp), products=products, gate=gate)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    m = r.metrics
    out = {f"{stage}_trial_wall_s": wall / trials, f"{stage}_trial_cpu_s": cpu / trials,
           f"{stage}_images_per_trial": m["images_rendered"] / trials,
           f"{stage}_physics_steps_per_trial": m["physics_steps"] / trials}
    if stage == "visual_grasp":
        out["visual_grasp_bench_success_rate"] = m["grasp_success_rate"]
        out["visual_grasp_bench_open_loop_success_rate"] = m["open_loop_success_rate"]
    return out


def figures() -> dict[str, float]:
    products = {"arm_head_map": kinematic_arm_head_map()}
    out = {}
    out.update(_stage_cost("reach", 6, products))
    # the cost of a training grasp: the held-out evaluation (20 grasps to its last checkpoint)
    # is measured in the curricula
    out.update(_stage_cost("visual_grasp", 6, products, heldout_placements=0,
                           gate={"grasp_success_rate": {"min": 0.0}}))
    return out
