"""Stage `observe_task`: watch a demonstrated table task and describe it (D5.2 section 4.3,
Figure 9).

Each demonstration: the experimenter seats the demonstrator (turned about the task area by a
random angle the robot is not told), lays the objects out in its reach (for the extra
same-colour demonstrations, two of them painted one colour), the demonstrator moves them (a few pick-and-place moves, one of which changes no ordering, only
distances), and the robot, head still and eyes verged on the demonstrator's side of the table
(the whole task area, hand at rest included, is in both eyes' view), watches online: multi-object
Kalman tracking of every palette-coloured object and of the skin-coloured hand, static / moving
/ being-moved states, the demonstrator's facing (imitation/viewpoint.py), task points, and at
each task point the objects (colour, shape) and their relations from the demonstrator's side
(as estimated) and its own. Ground truth (the script's objects, hand,
what covers what) is recorded next to what the robot believed, in `_measure*` functions only,
and scored at the end.

Logged (topics under /<label>/): `eyes/left|right` (at log.image_hz), `tracks` (every frame:
each track's id, colour, state, position, velocity, seen/occluded; the hand; the cues),
`task_point` (each key point: step kind, relations from both views), `demonstration` (per
demonstration: scores and the description).
"""

from __future__ import annotations

import math

import numpy as np

from devstages.control.gaze import solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, head_model_from_world
from devstages.core.stage import Stage
from devstages.imitation.demo_scripts import TaskArea, random_task
from devstages.imitation.demo_truth import demonstration_truth
from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.imitation.relations import ROBOT, Viewer
from devstages.imitation.scoring import SeenFrame, TruthFrame, score_demonstration
from devstages.imitation.task_description import TaskDescription
from devstages.perception.multi_tracker import TrackerParams
from devstages.palette import (COLOURS, DEMONSTRATOR_HAND_COLOUR, DEMONSTRATOR_SHIRT_COLOUR,
                               OBJECT_COLOURS)
from devstages.stages.observe_task.metrics import (demo_summary, gate_values,
                                                   loggable_description, loggable_relations,
                                                   observe_metrics)
from devstages.stages.observe_task.params import ObserveTaskParams, _check_range
from devstages.stages.observe_task.topics import TOPICS

# white is left out: grey walls and the specular highlights of every object match it
WATCHED_COLOURS = tuple(c for c in OBJECT_COLOURS if c != "white")


class ObserveTaskStage(Stage):
    name = "observe_task"
    topics = TOPICS
    Params = ObserveTaskParams
    requires = ()
    provides = ("task_description",)
    robot_needs = {"groups": ("head", "eyes"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye")}
    default_gate = {"keyframe_precision": {"min": 0.9}, "keyframe_recall": {"min": 0.9},
                    "relation_accuracy": {"min": 0.95}, "track_id_switches": {"max": 0},
                    "viewpoint_error_deg": {"max": 3.0}, "objects_sharing_colour": {"min": 2}}
    summary = "watch a demonstrated task, track objects and hand, mark task points, describe them"

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = _check_range("look_at_m", params.look_at_m, 3)
        problems += _check_range("area_x_m", params.area_x_m)
        problems += _check_range("area_y_m", params.area_y_m)
        if len(params.seat_turn_deg) != 2 or params.seat_turn_deg[0] > params.seat_turn_deg[1]:
            problems.append(("seat_turn_deg", "expected (min, max) with min <= max, got "
                             f"{list(params.seat_turn_deg)}"))
        if scene.demonstrator is None:
            problems.append(("demonstrations", "the scene has no demonstrator: add "
                             "`demonstrator: {}` under scene"))
        objects = {o.name: o for o in scene.objects}
        names = params.objects or tuple(n for n, o in objects.items() if not o.kinematic)
        for n in names:
            if n not in objects:
                problems.append(("objects", f"the scene has no object '{n}'"))
            elif objects[n].kinematic:
                problems.append(("objects", f"'{n}' is kinematic: the demonstrator cannot "
                                 "pick it up"))
            elif objects[n].colour not in WATCHED_COLOURS:
                problems.append(("objects", f"'{n}' is {objects[n].colour}, not a colour the "
                                 f"robot can tell from the scenery ({', '.join(WATCHED_COLOURS)})"))
        if len(names) < 2:
            problems.append(("objects", "a task needs at least two objects"))
        if "arm" in robot.groups and len(params.arm_rest_rad) != len(robot.groups["arm"].joints):
            problems.append(("arm_rest_rad", f"expected {len(robot.groups['arm'].joints)} "
                             f"values, got {len(params.arm_rest_rad)}"))
        return problems

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("keyframe_precision", "keyframe_recall", "relation_accuracy",
                "track_id_switches", "occluded_frames", "demonstrations", "frames",
                "frames_per_demonstration", "task_points_true", "task_points_detected",
                "keyframe_delay_frames", "step_kind_accuracy", "depth_relation_accuracy",
                "absolute_position_error_cm",
                "position_error_cm", "shape_accuracy", "motion_state_accuracy",
                "hand_error_cm", "relations_judged", "images_rendered",
                "viewpoint_error_deg", "viewpoint_error_max_deg", "viewpoint_frames",
                "objects_sharing_colour", "same_colour_demonstrations",
                "same_colour_relation_accuracy", "near_margin_relations",
                "near_margin_accuracy")

    @classmethod
    def metric_help(cls):
        return {
            "keyframe_precision": "key frames marked that fall on a true task state (within "
                                  "the tolerance), one per state",
            "keyframe_recall": "true task states (long enough to confirm) that got a key frame",
            "relation_accuracy": "D5.2's relations (left of, right of, between; from both "
                                 "points of view) at found key frames that match the truth",
            "depth_relation_accuracy": "the same for in front of / behind (nearer to / farther "
                                       "from the viewer): stereo depth, not gated",
            "track_id_switches": "times a true object was matched to a different track",
            "occluded_frames": "frames in which the demonstrator covered some object",
            "step_kind_accuracy": "found steps correctly called relational or absolute",
            "absolute_position_error_cm": "where an absolute step put the moved object, robot's "
                                          "estimate against the truth",
            "shape_accuracy": "objects whose shape (from shading) is right",
            "motion_state_accuracy": "frames x objects whose static/moving/being-moved state "
                                     "is right (objects not covered)",
            "viewpoint_error_deg": "mean over demonstrations of |estimated - true| facing of "
                                   "the demonstrator (the robot is not told where it sits)",
            "objects_sharing_colour": "the most objects of one colour in a demonstration "
                                      "(identities tracked through motion and occlusion)",
            "same_colour_relation_accuracy": "relation_accuracy over the painted "
                                             "demonstrations alone",
            "near_margin_relations": "scored relations whose true separation is within "
                                     "near_margin_m of the margin",
            "near_margin_accuracy": "of those, the share the robot got right",
        }

    def __init__(self, params: ObserveTaskParams, ctx) -> None:
        super().__init__(params, ctx)
        self._ready = False

    # ---- set-up ---------------------------------------------------------------------------------
    def _names(self, world) -> list[str]:
        p = self.params
        return list(p.objects or [n for n in world.experimenter.object_names()
                                  if not world.experimenter.object_spec(n).kinematic])

    def _prepare(self, ctx) -> None:
        """Clear other objects away, arm out of view, head and eyes on the task area."""
        world, p = ctx.world, self.params
        names = self._names(world)
        for other in world.experimenter.object_names():
            if other not in names:
                world.experimenter.hide(other)
        if "arm" in world.groups:
            world.command_joints("arm", np.array(p.arm_rest_rad))
        head = head_model_from_world(world)
        look = np.array(p.look_at_m, float)
        q_neck = solve_neck(head, look, world.read_joints(NECK), iterations=10)
        q_eyes = solve_eyes(head, look, q_neck, head.eyes_rest_rad, iterations=10)
        world.command_joints(NECK, q_neck)
        world.command_joints(EYES, q_eyes)
        world.step(int(round(1.5 / world.dt_s)))  # let the motors get there
        # the head is held still for the whole stage: its readings are averaged over all of it,
        # starting with a short still look before the first demonstration
        self._head = _StillHead({g: len(world.groups[g].joint_names) for g in (NECK, EYES)})
        for _ in range(p.head_reads):
            world.step(1)
            self._head.add({g: world.read_joints(g) for g in (NECK, EYES)})
        self._ready = True

    def _setup_trial(self, world, rng, paint: bool) -> dict[str, str]:
        """Seat the demonstrator (turned at random), paint two objects one colour if asked, lay
        the objects out and start the demonstrator's script. Returns each object's colour."""
        p = self.params
        names = self._names(world)
        exp = world.experimenter
        turn = math.radians(float(rng.uniform(*p.seat_turn_deg)))
        world.demonstrator.seat(turn, (float(np.mean(p.area_x_m)), float(np.mean(p.area_y_m))))
        for n in names:
            exp.restore_colour(n)  # the last demonstration's paint comes off
        same: tuple[tuple[str, str], ...] = ()
        if paint:
            a, b = (names[int(i)] for i in rng.choice(len(names), 2, replace=False))
            exp.recolour(b, exp.painted_colour(a))
            same = ((a, b),)
        colours = {n: exp.painted_colour(n) for n in names}  # what the eyes will see
        area = TaskArea(x_m=tuple(p.area_x_m), y_m=tuple(p.area_y_m), margin_m=p.margin_m,
                        clear_m=p.relation_band_m, near_m=p.near_margin_m,
                        near_pairs=int(p.near_margin_m > p.relation_band_m and
                                       (len(names) > 2 or not paint)),  # one pair: kept apart
                        same_colour=same,
                        shoulder_xy_m=tuple(world.demonstrator.shoulder_m[:2]),
                        rest_xy_m=tuple(world.demonstrator.rest_hand_m[:2]))
        plan = random_task(rng, names, n_moves=p.moves, area=area, hold_s=p.hold_s)
        world.demonstrator.reset()
        world.demonstrator.stop()
        for n, (x, y) in plan.layout_m.items():
            world.experimenter.place(n, world.experimenter.resting_position_m(n, x, y),
                                     yaw_rad=float(rng.uniform(0, np.pi / 2)))
        world.step(int(round(0.2 / world.dt_s)))
        world.demonstrator.play(plan.steps)
        return colours

    # ---- one attempt --------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p, world = self.params, ctx.world
        if not self._ready:
            self._prepare(ctx)
        steps = max(1, int(round(p.frame_period_s / world.dt_s)))
        dt = steps * world.dt_s
        obs_params = ObserverParams(dt_s=dt, margin_m=p.margin_m,
                                    confirm_frames=p.confirm_frames,
                                    tracker=TrackerParams(dt_s=dt))
        total = p.demonstrations + p.same_colour_demonstrations
        scores, descriptions, truths, strips, images = [], [], [], [], 0
        try:
            for demo in range(total):
                result = self._demonstration(ctx, obs_params, steps, demo, attempt,
                                             paint=demo >= p.demonstrations)
                score, description, record, strip, frames = result
                images += frames
                scores.append(score)
                if demo < p.demonstrations:
                    descriptions.append(description)
                    truths.append(record)
                strips.append(strip)
                ctx.progress(demo + 1, total, **gate_values(scores))
        finally:
            world.demonstrator.seat(0.0)
            for n in self._names(world):
                world.experimenter.restore_colour(n)
        ctx.provide("task_description", TaskDescription(descriptions, truths))
        from devstages.stages.observe_task.plots import plot_strip
        plot_strip(ctx.plots_dir / f"{ctx.label}_task_points.png", *strips[0], dt_s=dt,
                   title=f"{ctx.label}: demonstration 0 of {total}")
        return observe_metrics(scores, images)

    def _demonstration(self, ctx, obs_params: ObserverParams, steps: int, demo: int,
                       attempt: int, paint: bool):
        """One demonstration watched and scored: (score, description, what truly happened
        (for imitate_task's scoring), plot strip, frames)."""
        p, world = self.params, ctx.world
        dt = steps * world.dt_s
        colours = self._setup_trial(world, ctx.rng, paint)
        palette = {c: COLOURS[c] for c in WATCHED_COLOURS}
        intr = {e: world.camera_intrinsics(e) for e in ("left", "right")}
        observer = TaskObserver(obs_params, palette, COLOURS[DEMONSTRATOR_HAND_COLOUR], intr,
                                shirt_rgb=COLOURS[DEMONSTRATOR_SHIRT_COLOUR],
                                table_rgb=COLOURS["table"])
        truth, seen, key_images, frames = self._watch(ctx, observer, steps, demo)
        true_yaw = self._measure_viewpoint(world)
        score, states, names = score_demonstration(
            truth, seen, observer.key_points, observer.viewers,
            true_viewers=(Viewer("demonstrator", true_yaw), ROBOT), dt_s=dt, colours=colours,
            margin_m=p.margin_m, band_m=p.relation_band_m, change_m=obs_params.change_m,
            required_frames=int(np.ceil(p.min_state_s / dt - 1e-9)),
            tolerance=p.keyframe_tolerance_frames, near_m=p.near_margin_m)
        shapes = self._score_shapes(world, observer, names)
        error_deg = abs(math.degrees(math.remainder(observer.viewpoint.yaw_rad - true_yaw,
                                                    2 * math.pi)))
        sharing = max(list(colours.values()).count(c) for c in set(colours.values()))
        extra = {"viewpoint_error_deg": error_deg, "viewpoint_frames": observer.viewpoint.frames,
                 "objects_sharing_colour": sharing, "painted": paint}
        description = observer.description()
        ctx.log("demonstration", {"demonstration": demo, "attempt": attempt,
                                  "frames": len(truth), **demo_summary(score, shapes),
                                  "viewpoint_true_deg": math.degrees(true_yaw),
                                  "viewpoint_seen_deg": math.degrees(observer.viewpoint.yaw_rad),
                                  **extra, "description": loggable_description(description)})
        strip = (key_images, description, states, seen, truth, score)
        record = self._measure_truth(world, states, obs_params.change_m, true_yaw)
        return (score, shapes, extra), description, record, strip, frames

    def _watch(self, ctx, observer: TaskObserver, steps: int, demo: int):
        """Frame by frame until the script is done: render, look, record the truth, step."""
        world, p = ctx.world, self.params
        names = self._names(world)
        truth, seen, key_images = [], [], []
        start = world.time_s
        cache: dict = {}
        while world.demonstrator.busy and world.time_s - start < p.max_demo_s:
            # the head is held still: averaging its readings filters the encoder noise
            joints = self._head.add({g: world.read_joints(g) for g in (NECK, EYES)})
            images = world.render_eyes()
            frame = observer.observe(images, world.eye_poses(joints))
            truth.append(self._measure_frame(world, names, cache))
            tracks = {t.id: (t.position_m, t.matched, t.state, t.colour)
                      for t in observer.tracker.tracks}
            seen.append(SeenFrame(tracks, observer.hand.position_m if observer.hand.seen else None,
                                  frame.key_point.point.index if frame.key_point else None))
            ctx.log("tracks", {"demonstration": demo, **frame.message})
            ctx.log_images("eyes", images)
            if frame.key_point is not None:
                key_images.append(images["left"])
                k = frame.key_point
                ctx.log("task_point", {"demonstration": demo, "index": k.point.index,
                                       "frame": k.point.frame, "step": k.step,
                                       "moved": list(k.point.moved),
                                       "relations": loggable_relations(k.relations)})
            world.step(steps)
        return truth, seen, key_images, len(truth)

    def _measure_frame(self, world, names: list[str], cache: dict) -> TruthFrame:
        """What really is, for scoring only (occlusion renders reused while nothing moves)."""
        truth = world.truth
        positions = {n: truth.object_position(n) for n in names}
        hand = truth.demonstrator_hand_position()
        key = np.concatenate([*positions.values(), hand])
        if "key" not in cache or np.max(np.abs(cache["key"] - key)) > 1e-4:
            cache["key"] = key
            cache["occlusion"] = {n: v for n, v in truth.demonstrator_occlusion().items()
                                  if n in positions}
        return TruthFrame(positions, hand, dict(cache["occlusion"]), world.demonstrator.holding)

    def _measure_truth(self, world, states, change_m: float, true_yaw_rad: float) -> dict:
        """What the demonstrator truly did (scoring only: imitate_task scores against it)."""
        specs = {n: world.experimenter.object_spec(n) for n in self._names(world)}
        objects = [{"name": n, "colour": s.colour, "shape": s.shape} for n, s in specs.items()]
        return demonstration_truth(states, objects, true_yaw_rad, self.params.margin_m, change_m)

    def _measure_viewpoint(self, world) -> float:
        """Which way the demonstrator truly faced (scoring only)."""
        return float(world.truth.demonstrator_yaw_rad())

    def _score_shapes(self, world, observer: TaskObserver, names: dict[int, str]) -> list[bool]:
        return [observer.shape_of(i) == world.experimenter.object_spec(n).shape
                for i, n in names.items()]


class _StillHead:
    """Running mean of a head's joint readings while it is held still (encoder noise filter)."""

    def __init__(self, sizes: dict[str, int]) -> None:
        self.sums = {g: np.zeros(n) for g, n in sizes.items()}
        self.reads = 0

    def add(self, readings: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        self.reads += 1
        for g, q in readings.items():
            self.sums[g] += q
        return self.mean()

    def mean(self) -> dict[str, np.ndarray]:
        return {g: s / max(self.reads, 1) for g, s in self.sums.items()}
