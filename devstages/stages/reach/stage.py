"""Stage `reach`: visually initiated reaching, open loop (D5.2 section 4.2, first stage of object
reaching): "the estimated Arm-Head map allows the system to (crudely) move the hand towards an
object. The problem with this (open-loop) approach is the absence of a mechanism for error
correction."

Each trial: an object lies on the table (a randomized placement, or a reachable object of the
near_space_map product, re-foveated from the head posture the map stored); the robot foveates it,
the arm-head map turns its head coordinates into a hand target, and the multimodal VITE
controller moves the palm there through a pre-grasp point (`devstages.grasping.bench`). No visual feedback,
no correction. This is the honest baseline `visual_grasp` must beat.

Metrics: `reach_error_cm` (palm centre to where the object was, truth, median and mean over the
trials), `reach_success_rate` (within `success_tolerance_m`: the open jaws leave 1.5-2 cm either
side of a 4-5 cm object, so a palm further off puts a jaw on the object instead of around it).

Logged: `/<label>/eyes/*` (images at log.image_hz), `/<label>/trial` (per trial: object,
perceived head coordinates, stereo estimate, target, error).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.core.stage import Stage, param
from devstages.grasping.bench import GraspBench
from devstages.grasping.params import GraspBenchParams, bench_problems
from devstages.stages.reach.topics import TOPICS


@dataclass(frozen=True)
class ReachParams(GraspBenchParams):
    trials: int = param(20, min=1, max=10000,
                        help="randomized placements (each perceived by the robot)")



class ReachStage(Stage):
    name = "reach"
    topics = TOPICS
    Params = ReachParams
    requires = ("arm_head_map",)
    provides = ()
    robot_needs = {"groups": ("head", "eyes", "arm", "hand"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand", "hand_marker")}
    default_gate = {"reach_error_cm": {"max": 10.0}, "found_rate": {"min": 0.9}}
    summary = "open-loop reach through the arm-head map to objects on the table (the baseline)"

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("reach_error_cm", "reach_error_mean_cm", "reach_success_rate", "found_rate",
                "trials", "images_rendered", "physics_steps")

    @classmethod
    def metric_help(cls):
        return {"reach_error_cm": "median palm centre to object at the end of the reach (truth)",
                "reach_error_mean_cm": "mean of the same",
                "reach_success_rate": "fraction of reaches ending within success_tolerance_m",
                "found_rate": "fraction of objects the eyes found and foveated",
                "trials": "reaches attempted", "images_rendered": "stereo pairs rendered",
                "physics_steps": "physics steps run"}

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        return bench_problems(params, scene, robot)

    def __init__(self, params, ctx) -> None:
        super().__init__(params, ctx)
        self.bench: GraspBench | None = None

    def trial_list(self, ctx) -> list[dict]:
        """Mapped objects first (as the near-space map stored them), then random placements."""
        out = []
        nsm = ctx.products.get("near_space_map") if self.params.use_near_space_map else None
        if nsm is not None:
            for obj in nsm.reachable():
                out.append({"mapped": obj})
        for name, x, y in self.bench.placements(ctx.rng):
            out.append({"name": name, "x": x, "y": y})
        return out

    def _setup_trial_start(self, ctx, trial) -> tuple[str, np.ndarray, dict]:
        """Place the object (or find the mapped one) and return (name, start, head hint)."""
        world = ctx.world
        if "mapped" in trial:
            obj = trial["mapped"]
            found = self.bench._score_mapped_object(world, obj.colour)
            for group, q in world.home().items():
                world.set_joints(group, q)
            world.set_joints("arm", np.array(self.params.arm_rest_rad))
            name, start = found if found else (None, None)
            return name, start, {"neck": np.array(obj.head_rad), "eyes": np.array(obj.eyes_rad),
                                 "colour": obj.colour}
        start = self.bench._setup_trial(world, trial["name"], trial["x"], trial["y"])
        colour = world.experimenter.object_spec(trial["name"]).colour
        return trial["name"], start, {"colour": colour}

    def run(self, ctx, attempt: int) -> dict[str, float]:
        if self.bench is None:
            self.bench = GraspBench(self.params, ctx)
        bench = self.bench
        bench.images = bench.physics_steps = 0
        trials = self.trial_list(ctx)
        errors, found = [], []
        for k, trial in enumerate(trials):
            name, start, hint = self._setup_trial_start(ctx, trial)
            seen = bench.perceive(ctx, hint["colour"], neck=hint.get("neck"),
                                  eyes=hint.get("eyes"))
            found.append(seen is not None and name is not None)
            record = {"trial": k, "object": name, "found": found[-1],
                      "mapped": "mapped" in trial}
            if found[-1]:
                grasp, pre, via, _ = bench.grasp_plan(seen.target_m)
                bench.reach_pregrasp(ctx, pre, via)
                bench.reach(ctx, bench.family.posture(grasp))
                errors.append(bench._score_reach(ctx.world, start))
                record.update(head_coords=seen.head_coords.tolist(),
                              stereo_m=seen.fixation_m.tolist(), target_m=seen.target_m.tolist(),
                              error_cm=100 * errors[-1])
            ctx.log("trial", record)
            ctx.progress(k + 1, len(trials), reach_error_cm=100 * float(np.median(errors))
                         if errors else float("nan"))
        tol = self.params.success_tolerance_m
        err = np.array(errors)
        return {
            "reach_error_cm": 100 * float(np.median(err)) if len(err) else float("nan"),
            "reach_error_mean_cm": 100 * float(np.mean(err)) if len(err) else float("nan"),
            "reach_success_rate": float(np.mean(err <= tol)) * len(err) / max(len(trials), 1)
            if len(err) else 0.0,
            "found_rate": float(np.mean(found)) if found else float("nan"),
            "trials": float(len(trials)),
            "images_rendered": float(bench.images),
            "physics_steps": float(bench.physics_steps),
        }
