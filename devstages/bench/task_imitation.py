"""Bench figures for `imitate_task`: CPU and wall time per task, stereo pairs per task, and its
measured outcomes, at its defaults (10 tasks) on a task description of the pathway's scene.

The stage needs an arm-head map and a task description: the bench uses the kinematic arm-head
map of the world-awareness bench and a scripted description (the three objects of the pathway's
scene, a swap of two of them and a move that changes no ordering), so it times imitate_task
alone, not the stages before it.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import yaml

REPO_ROOT = Path(__file__).resolve().parents[2]


def scripted_description():
    """Three objects: red sphere left of green box left of blue cylinder (demonstrator's view);
    an absolute move of the red sphere (2 cm further to the demonstrator's left, no ordering
    changed), then the green box to the demonstrator's left of the red sphere."""
    from devstages.imitation.demo_truth import truth_from_layouts
    from devstages.imitation.relations import ROBOT, across_the_table, describe
    from devstages.imitation.task_description import TaskDescription

    demo_view = across_the_table()
    objects = [{"name": "red sphere", "colour": "red", "shape": "sphere", "track": 0},
               {"name": "green box", "colour": "green", "shape": "box", "track": 1},
               {"name": "blue cylinder", "colour": "blue", "shape": "cylinder", "track": 2}]
    # robot frame: the demonstrator's left is the robot's -y
    layouts = [{"red sphere": (0.48, -0.10), "green box": (0.50, 0.02), "blue cylinder": (0.47, 0.14)},
               {"red sphere": (0.48, -0.13), "green box": (0.50, 0.02), "blue cylinder": (0.47, 0.14)},
               {"red sphere": (0.48, -0.13), "green box": (0.46, -0.25), "blue cylinder": (0.47, 0.14)}]
    points = []
    for k, layout in enumerate(layouts):
        pos = {n: [x, y, 0.655] for n, (x, y) in layout.items()}
        rel = {v.name: [r.as_list() for r in describe({n: p[:2] for n, p in pos.items()}, v, 0.03)]
               for v in (demo_view, ROBOT)}
        step = "initial" if k == 0 else "absolute" if k == 1 else "relational"
        moved = [] if k == 0 else ["red sphere"] if k == 1 else ["green box"]
        points.append({"index": k, "frame": 10 * k, "time_s": float(k), "step": step,
                       "moved": moved, "positions_m": pos, "relations": rel, "absolute_m": {}})
    demo = {"viewers": {"robot": 0.0, "demonstrator": demo_view.yaw_rad}, "margin_m": 0.03,
            "frames": 30, "objects": objects, "task_points": points}
    # what the demonstrator truly did, with the scene's objects (scoring only)
    scene_name = {"red sphere": "red_ball", "green box": "green_block",
                  "blue cylinder": "blue_cylinder"}
    truth = truth_from_layouts([{scene_name[n]: xy for n, xy in layout.items()}
                                for layout in layouts],
                               [{"name": scene_name[o["name"]], "colour": o["colour"],
                                 "shape": o["shape"]} for o in objects],
                               demo_view.yaw_rad, 0.03, [10 * k for k in range(len(layouts))])
    return TaskDescription([demo], [truth])


def figures() -> dict[str, float]:
    from devstages.bench.world_awareness import kinematic_arm_head_map
    from devstages.testing import run_single_stage

    scene = yaml.safe_load((REPO_ROOT / "configs" / "pathway.yaml").read_text())["scene"]
    products = {"arm_head_map": kinematic_arm_head_map(samples=300),
                "task_description": scripted_description()}
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="devstages-bench-task-imitation-") as tmp:
        wall, cpu = time.perf_counter(), time.process_time()
        r = run_single_stage("imitate_task", {}, scene=scene, out_dir=Path(tmp), products=products,
                             gate={"tasks": {"min": 0}})
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    m = r.metrics
    tasks = max(m["tasks"], 1.0)
    out.update({"imitate_task_wall_s": wall, "imitate_task_cpu_s": cpu,
                "imitate_task_cpu_s_per_task": cpu / tasks,
                "imitate_task_stereo_pairs_per_task": m["images_rendered"] / tasks})
    for key in ("task_success_rate", "step_success_rate", "absolute_step_error_cm",
                "pick_success_rate", "place_stay_rate", "turn_overlap_s", "response_latency_s"):
        out[f"imitate_task_{key}"] = m[key]
    return out


if __name__ == "__main__":
    for name, value in figures().items():
        print(f"{name:48s} {value:.4g}")
