"""Stage `saccade_map`: learn to foveate a seen target in one eye movement, by babbling.

Infants' first saccades fall short and need corrections; the saccade map is learned from
looking. The robot holds its neck still, makes random eye movements while a target stays put,
and sees where the target moved in each eye's image: pairs (offset before, offset after, eye
movement) from which it fits the map retinal offset -> eye movement (saccade_map.py). It is
never told its focal lengths or eye geometry. Then it is tested on fresh targets: one saccade
from the first look, then one corrective saccade.

Metrics are scored with the TRUE eye poses and intrinsics (`world.truth`, in `_measure_*`
only); the robot itself sees only colour-blob centroids in the rendered images.
Logged: `/<label>/babble` (each pair), `/<label>/saccade` (each test), `/<label>/eyes/<eye>`
(images at log.image_hz). Plot: `plots/<label>_saccades.png`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devstages.core.stage import Stage, param
from devstages.perception.blobs import find_in_eyes
from devstages.topic_schema import named

from devstages_saccades.saccade_map import SaccadeMap, offset_features


@dataclass(frozen=True)
class SaccadeParams:
    babble_moves: int = param(40, min=4, help="random eye movements looked at while learning")
    test_saccades: int = param(20, min=1, help="fresh targets the learned map is tested on")
    max_move_rad: float = param(0.25, min=0.01, max=1.0, unit="rad",
                                help="largest babbled change of each eye joint")
    target: str = param("target", help="scene object looked at (a kinematic sphere)")
    target_distance_range_m: tuple[float, ...] = param(
        (0.3, 0.7), unit="m", help="target distance from the eyes (min, max)")
    target_offset_rad: float = param(0.25, min=0.0, max=1.0, unit="rad",
                                     help="largest angle of a target from the resting gaze")
    table_clearance_m: float = param(0.03, min=0.0, unit="m",
                                     help="least height of the target above the table top")
    settle_s: float = param(0.15, min=0.01, max=2.0, unit="s",
                            help="time an eye movement is given before the next look")
    ridge: float = param(1e-4, min=0.0, help="ridge regularisation of the map's fit")
    eye_group: str = param("eyes", help="joint group that moves the eyes")
    neck_group: str = param("head", help="joint group held still (the neck)")
    arm_rest_rad: tuple[float, ...] = param(
        (), unit="rad", help="posture of the 'arm' group during the trials, out of the eyes' "
        "view (empty: leave the arm at home)")


_PER_EYE = [{"name": "string", "centroid_px": ["number"]}]  # the eyes' names are the robot's


class SaccadeMapStage(Stage):
    """Learn a saccade map from eye babbling; gate on one-shot and corrected saccade errors."""

    name = "saccade_map"
    Params = SaccadeParams
    provides = ("saccade_map",)
    default_gate = {"saccade_error_px": {"max": 1.0}, "corrected_error_px": {"max": 0.75},
                    "found_rate": {"min": 0.9}}
    summary = "learn retinal offset -> eye movement by babbling; one-shot saccades to targets"
    retry_keeps_learning = True  # a retry babbles more and refits on every pair so far
    # every signal it logs, declared once (a name ending in "?" may be absent): the log's schema
    topics = {
        "babble": {"k": "integer", "used": "boolean", "why?": "string",
                   "before_px?": _PER_EYE, "after_px?": _PER_EYE, "move_rad?": ["number"]},
        "saccade": {"k": "integer", "found": "boolean", "seen_px?": _PER_EYE,
                    "initial_error_px?": "number", "saccade_error_px?": "number",
                    "corrected_error_px?": "number"},
    }

    @classmethod
    def metric_names(cls, params):
        return ("saccade_error_px", "saccade_error_p90_px", "corrected_error_px",
                "initial_error_px", "error_reduction", "found_rate", "babble_pairs")

    @classmethod
    def metric_help(cls):
        return {"saccade_error_px": "true target distance from the image centres after one "
                                    "saccade, mean over found targets and both eyes",
                "corrected_error_px": "the same after one corrective saccade",
                "initial_error_px": "the same before the saccade (how far targets were)",
                "error_reduction": "1 - saccade_error_px / initial_error_px",
                "found_rate": "test targets seen in both eyes at the first look",
                "babble_pairs": "babbling pairs the map was fitted to"}

    @classmethod
    def check_params(cls, params, scene, robot):
        problems = []
        objects = {o.name: o for o in scene.objects}
        if params.target not in objects:
            problems.append(("target", f"the scene has no object '{params.target}'"))
        elif not objects[params.target].kinematic:
            problems.append(("target", f"scene object '{params.target}' must be kinematic"))
        for key in ("eye_group", "neck_group"):
            if getattr(params, key) not in robot.groups:
                problems.append((key, f"the robot has no joint group '{getattr(params, key)}' "
                                 f"(groups: {', '.join(robot.groups)})"))
        if params.arm_rest_rad:
            arm = robot.groups.get("arm")
            if arm is None or len(arm.joints) != len(params.arm_rest_rad):
                problems.append(("arm_rest_rad", "expected one value per joint of the robot's "
                                 f"'arm' group ({', '.join(arm.joints) if arm else 'none'})"))
        low, high = (tuple(params.target_distance_range_m) + (0.0, 0.0))[:2]
        if len(params.target_distance_range_m) != 2 or not 0 < low <= high:
            problems.append(("target_distance_range_m", "expected (min, max) with 0 < min <= "
                             "max"))
        return problems

    def __init__(self, params, ctx):
        super().__init__(params, ctx)
        self.before, self.after, self.moves = [], [], []

    # ---- one attempt ----------------------------------------------------------------------------
    def run(self, ctx, attempt):
        p, world = self.params, ctx.world
        eyes = tuple(sorted(world.render_eyes()))  # the eye names; one look to learn them
        self._eyes = eyes
        for k in range(p.babble_moves):
            self._babble(ctx, k)
            ctx.progress(k + 1, p.babble_moves + p.test_saccades, babble_pairs=len(self.moves))
        if len(self.moves) < 4 * len(eyes) + 1:
            raise RuntimeError(f"saccade_map: only {len(self.moves)} babbling pairs saw the "
                               "target in both eyes before and after; widen the eyes' view "
                               "(target_offset_rad smaller, max_move_rad smaller)")
        group = world.groups[p.eye_group]
        smap = SaccadeMap.fit(group.joint_names, eyes, np.array(self.before),
                              np.array(self.after), np.array(self.moves), ridge=p.ridge)
        initial, first, corrected = [], [], []
        for k in range(p.test_saccades):
            errors = self._test(ctx, smap, k)
            if errors is not None:
                initial.append(errors[0])
                first.append(errors[1])
                corrected.append(errors[2])
            ctx.progress(p.babble_moves + k + 1, p.babble_moves + p.test_saccades,
                         saccade_error_px=float(np.mean(first)) if first else math.nan)
        ctx.provide("saccade_map", smap)
        self._plot(ctx, initial, first, corrected)
        nan = math.nan
        return {
            "saccade_error_px": float(np.mean(first)) if first else nan,
            "saccade_error_p90_px": float(np.percentile(first, 90)) if first else nan,
            "corrected_error_px": float(np.mean(corrected)) if corrected else nan,
            "initial_error_px": float(np.mean(initial)) if initial else nan,
            "error_reduction": 1.0 - float(np.mean(first)) / float(np.mean(initial))
            if first else nan,
            "found_rate": len(first) / p.test_saccades,
            "babble_pairs": float(len(self.moves)),
        }

    # ---- babbling and testing ---------------------------------------------------------------------
    def _look(self, ctx):
        """Render, find the target in each eye: ({eye: (u, v)} or None if an eye misses it)."""
        world = ctx.world
        images = world.render_eyes()
        ctx.log_images("eyes", images)
        colour = self._colour_rgb
        blobs = find_in_eyes(images, colour)
        if any(b is None or b.touches_border for b in blobs.values()):
            return None
        return {eye: tuple(float(c) for c in blobs[eye].centroid_px) for eye in self._eyes}

    def _features(self, ctx, centroids) -> np.ndarray:
        intr = ctx.world.camera_intrinsics(self._eyes[0])  # image size only
        return np.concatenate([offset_features(centroids[e], intr.width_px, intr.height_px)
                               for e in self._eyes])

    def _move_eyes(self, ctx, q) -> None:
        world = ctx.world
        world.command_joints(self.params.eye_group, q)
        world.step(max(1, int(round(self.params.settle_s / world.dt_s))))

    def _babble(self, ctx, k: int) -> None:
        p, world, rng = self.params, ctx.world, ctx.rng
        rest = self._setup_trial(ctx)
        before = self._look(ctx)
        if before is None:
            ctx.log("babble", {"k": k, "used": False, "why": "target not seen in both eyes"})
            return
        group = world.groups[p.eye_group]
        target_q = np.clip(rest + rng.uniform(-p.max_move_rad, p.max_move_rad, rest.shape),
                           group.lower_rad, group.upper_rad)
        self._move_eyes(ctx, target_q)
        after = self._look(ctx)
        used = after is not None
        if used:  # the movement is what the robot commanded: a servo goes where it is sent
            self.before.append(self._features(ctx, before))
            self.after.append(self._features(ctx, after))
            self.moves.append(target_q - rest)
        ctx.log("babble", {"k": k, "used": used, "before_px": named(before, "centroid_px"),
                           "after_px": None if after is None else named(after, "centroid_px"),
                           "move_rad": (target_q - rest).tolist()})

    def _test(self, ctx, smap: SaccadeMap, k: int):
        """(initial, after one saccade, after a corrective one) true errors, or None."""
        p, world = self.params, ctx.world
        rest = self._setup_trial(ctx)
        seen = self._look(ctx)
        if seen is None:
            ctx.log("saccade", {"k": k, "found": False})
            return None
        initial = self._measure_true_error_px(ctx)
        intr = world.camera_intrinsics(self._eyes[0])
        q = rest + smap.saccade(seen, intr.width_px, intr.height_px)
        self._move_eyes(ctx, q)
        first = self._measure_true_error_px(ctx)
        again = self._look(ctx)
        if again is not None:
            q = q + smap.saccade(again, intr.width_px, intr.height_px)
            self._move_eyes(ctx, q)
        corrected = self._measure_true_error_px(ctx)
        ctx.log("saccade", {"k": k, "found": True, "seen_px": named(seen, "centroid_px"),
                            "initial_error_px": initial,
                            "saccade_error_px": first, "corrected_error_px": corrected})
        return initial, first, corrected

    # ---- trial set-up and scoring (the only places that read world.truth) -----------------------
    def _setup_trial(self, ctx) -> np.ndarray:
        """Eyes and neck to rest, the target placed at random around the resting gaze; returns
        the rest posture of the eyes (what the robot commanded)."""
        p, world, rng = self.params, ctx.world, ctx.rng
        home = world.home()
        world.set_joints(p.neck_group, home[p.neck_group])
        world.command_joints(p.neck_group, home[p.neck_group])
        if p.arm_rest_rad:
            world.set_joints("arm", np.array(p.arm_rest_rad))
            world.command_joints("arm", np.array(p.arm_rest_rad))
        rest = np.asarray(home[p.eye_group], dtype=float)
        world.set_joints(p.eye_group, rest)
        world.command_joints(p.eye_group, rest)
        spec = world.experimenter.object_spec(p.target)
        from devstages.sim.scene_config import COLOURS  # the palette (no simulator import)

        self._colour_rgb = COLOURS[spec.colour]
        poses = [world.truth.eye_pose(e) for e in self._eyes]
        origin = np.mean([pose[:3, 3] for pose in poses], axis=0)
        gaze = np.mean([pose[:3, 2] for pose in poses], axis=0)
        right, down = poses[0][:3, 0], poses[0][:3, 1]
        floor = world.experimenter.table_top_z_m()
        floor = (floor if floor is not None else -math.inf) + p.table_clearance_m \
            + spec.size_m / 2
        for _ in range(200):
            a, b = rng.uniform(-p.target_offset_rad, p.target_offset_rad, 2)
            direction = gaze + math.tan(a) * right + math.tan(b) * down
            point = origin + rng.uniform(*p.target_distance_range_m) * direction \
                / np.linalg.norm(direction)
            if point[2] >= floor:
                break
        world.experimenter.place(p.target, point)
        world.step(1)
        self._target_m = point
        return rest

    def _measure_true_error_px(self, ctx) -> float:
        """Mean over the eyes of the target's true image distance from the centre (px)."""
        truth = ctx.world.truth
        errors = []
        for eye in self._eyes:
            intr = truth.camera_intrinsics(eye)
            uv = truth.project(eye, self._target_m, inside_only=False)
            diagonal = math.hypot(intr.width_px, intr.height_px)
            errors.append(diagonal if uv is None else
                          min(diagonal, float(np.linalg.norm(np.array(uv) - intr.centre_px))))
        return float(np.mean(errors))

    def _plot(self, ctx, initial, first, corrected) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ctx.plots_dir.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ax.scatter(initial, first, s=12, label="after one saccade")
        ax.scatter(initial, corrected, s=12, marker="x", label="after a corrective saccade")
        ax.set_xlabel("target's distance from the image centre before (px)")
        ax.set_ylabel("after (px)")
        ax.legend()
        fig.suptitle(f"{ctx.label}: {np.mean(first) if first else math.nan:.2f} px after one "
                     "saccade")
        fig.tight_layout()
        fig.savefig(ctx.plots_dir / f"{ctx.label}_saccades.png", dpi=90)
        plt.close(fig)
