"""Stage `observe_task`: watch a demonstrated table task and describe it (D5.2 section 4.3,
Figure 9).

Each demonstration: the experimenter lays the objects out in the demonstrator's reach, the
demonstrator moves them (a few pick-and-place moves, one of which changes no ordering, only
distances), and the robot, head still and eyes verged on the demonstrator's side of the table
(the whole task area, hand at rest included, is in both eyes' view), watches online: multi-object
Kalman tracking of every palette-coloured object and of the skin-coloured hand, static / moving
/ being-moved states, task points, and at each task point the objects (colour, shape) and their
relations from the demonstrator's side and its own. Ground truth (the script's objects, hand,
what covers what) is recorded next to what the robot believed, in `_measure*` functions only,
and scored at the end.

Logged (topics under /<label>/): `eyes/left|right` (at log.image_hz), `tracks` (every frame:
each track's id, colour, state, position, velocity, seen/occluded; the hand; the cues),
`task_point` (each key point: step kind, relations from both views), `demonstration` (per
demonstration: scores and the description).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.gaze import solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, head_model_from_world
from devstages.core.stage import Stage, param
from devstages.imitation.demo_scripts import TaskArea, random_task
from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.imitation.scoring import SeenFrame, TruthFrame, score_demonstration
from devstages.imitation.task_description import TaskDescription
from devstages.perception.multi_tracker import TrackerParams
from devstages.palette import COLOURS, DEMONSTRATOR_HAND_COLOUR, OBJECT_COLOURS
from devstages.topic_schema import named
from devstages.stages.observe_task.topics import TOPICS

# white is left out: grey walls and the specular highlights of every object match it
WATCHED_COLOURS = tuple(c for c in OBJECT_COLOURS if c != "white")


@dataclass(frozen=True)
class ObserveTaskParams:
    demonstrations: int = param(5, min=1, max=1000, help="randomized demonstrations watched")
    moves: int = param(3, min=1, max=8, help="pick-and-place moves per demonstration (one of "
                                             "them changes no ordering)")
    objects: tuple[str, ...] = param((), help="scene objects the task uses (empty: every "
                                              "non-kinematic object)")
    frame_period_s: float = param(0.0875, min=0.01, max=0.5, unit="s",
                                  help="time between two stereo frames (0.0875: about D5.2's "
                                       "234 frames for three moves)")
    hold_s: float = param(0.8, min=0.0, max=5.0, unit="s",
                          help="how long the demonstrator holds still after each move")
    look_at_m: tuple[float, ...] = param((0.52, 0.08, 0.66), unit="m",
                                         help="where the head points and the eyes verge (the "
                                              "middle of the demonstrator's task area)")
    arm_rest_rad: tuple[float, ...] = param((0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
                                            help="the robot's arm while it watches (out of view)")
    area_x_m: tuple[float, ...] = param((0.40, 0.58), unit="m",
                                        help="task area along the robot's x (min, max)")
    area_y_m: tuple[float, ...] = param((-0.16, 0.32), unit="m",
                                        help="task area along the robot's y (min, max)")
    demonstrator_yaw_deg: float = param(180.0, min=-360.0, max=360.0, unit="deg",
                                        help="which way the demonstrator faces in the robot's "
                                             "frame (180: across the table)")
    margin_m: float = param(0.03, min=0.0, max=0.2, unit="m",
                            help="separation below which two objects are level (no relation)")
    relation_band_m: float = param(0.01, min=0.0, max=0.1, unit="m",
                                   help="true separations this close to the margin are not "
                                        "scored (no eye could judge them)")
    confirm_frames: int = param(3, min=1, max=100,
                                help="quiet frames in a row that mark a task point")
    keyframe_tolerance_frames: int = param(3, min=0, max=30,
                                           help="a key frame this near a true task state counts")
    min_state_s: float = param(0.5, min=0.0, max=10.0, unit="s",
                               help="a true task state held at least this long must be found "
                                    "(shorter ones may be, uncounted)")
    head_reads: int = param(120, min=1, max=10000,
                            help="joint readings of the still head averaged (one per physics "
                                 "step) before the first demonstration; every frame adds one. "
                                 "Stereo depth is the vergence angle: one reading's encoder "
                                 "noise (0.01 rad) alone moves a point 0.6 m away by ~7 cm")
    max_demo_s: float = param(60.0, min=1.0, max=600.0, unit="s",
                              help="a demonstration longer than this is cut (a stuck script)")


def _check_range(key: str, values, n: int = 2) -> list[tuple[str, str]]:
    if len(values) != n:
        return [(key, f"expected {n} values, got {len(values)}: {list(values)}")]
    if n == 2 and values[0] >= values[1]:
        return [(key, f"min {values[0]} is not below max {values[1]}")]
    return []


class ObserveTaskStage(Stage):
    name = "observe_task"
    topics = TOPICS
    Params = ObserveTaskParams
    requires = ()
    provides = ("task_description",)
    robot_needs = {"groups": ("head", "eyes"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye")}
    default_gate = {"keyframe_precision": {"min": 0.9}, "keyframe_recall": {"min": 0.9},
                    "relation_accuracy": {"min": 0.95}, "track_id_switches": {"max": 0}}
    summary = "watch a demonstrated task, track objects and hand, mark task points, describe them"

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = _check_range("look_at_m", params.look_at_m, 3)
        problems += _check_range("area_x_m", params.area_x_m)
        problems += _check_range("area_y_m", params.area_y_m)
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
                "hand_error_cm", "relations_judged", "images_rendered")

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

    def _setup_trial(self, world, rng) -> object:
        """Lay the objects out and start the demonstrator's script."""
        p = self.params
        names = self._names(world)
        area = TaskArea(x_m=tuple(p.area_x_m), y_m=tuple(p.area_y_m), margin_m=p.margin_m,
                        shoulder_xy_m=tuple(world.scene.demonstrator.shoulder_m[:2]),
                        rest_xy_m=tuple(world.scene.demonstrator.rest_hand_m[:2]))
        plan = random_task(rng, names, n_moves=p.moves, area=area, hold_s=p.hold_s)
        world.demonstrator.reset()
        world.demonstrator.stop()
        for n, (x, y) in plan.layout_m.items():
            world.experimenter.place(n, world.experimenter.resting_position_m(n, x, y),
                                     yaw_rad=float(rng.uniform(0, np.pi / 2)))
        world.step(int(round(0.2 / world.dt_s)))
        world.demonstrator.play(plan.steps)
        return plan

    # ---- one attempt --------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p, world, rng = self.params, ctx.world, ctx.rng
        if not self._ready:
            self._prepare(ctx)
        steps = max(1, int(round(p.frame_period_s / world.dt_s)))
        dt = steps * world.dt_s
        palette = {c: COLOURS[c] for c in WATCHED_COLOURS}
        intr = {e: world.camera_intrinsics(e) for e in ("left", "right")}
        tracker = TrackerParams(dt_s=dt)
        obs_params = ObserverParams(dt_s=dt, margin_m=p.margin_m,
                                    demonstrator_yaw_deg=p.demonstrator_yaw_deg,
                                    confirm_frames=p.confirm_frames, tracker=tracker)
        required = int(np.ceil(p.min_state_s / dt - 1e-9))
        scores, descriptions, strips, images = [], [], [], 0
        for demo in range(p.demonstrations):
            self._setup_trial(world, rng)
            observer = TaskObserver(obs_params, palette, COLOURS[DEMONSTRATOR_HAND_COLOUR], intr)
            truth, seen, key_images, frames = self._watch(ctx, observer, steps, demo)
            images += frames
            score, states, names = score_demonstration(
                truth, seen, observer.key_points, observer.viewers, dt_s=dt,
                colours={n: world.experimenter.object_spec(n).colour for n in self._names(world)},
                margin_m=p.margin_m,
                band_m=p.relation_band_m, change_m=obs_params.change_m, required_frames=required,
                tolerance=p.keyframe_tolerance_frames)
            shapes = self._score_shapes(world, observer, names)
            description = observer.description()
            descriptions.append(description)
            scores.append((score, shapes))
            strips.append((key_images, description, states, seen, truth, score))
            ctx.log("demonstration", {"demonstration": demo, "attempt": attempt,
                                      "frames": len(truth), **_demo_summary(score, shapes),
                                      "description": _loggable_description(description)})
            ctx.progress(demo + 1, p.demonstrations, **_gate_values(scores))
        ctx.provide("task_description", TaskDescription(descriptions))
        from devstages.stages.observe_task.plots import plot_strip
        plot_strip(ctx.plots_dir / f"{ctx.label}_task_points.png", *strips[0], dt_s=dt,
                   title=f"{ctx.label}: demonstration 0 of {p.demonstrations}")
        return _metrics(scores, p.demonstrations, images)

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
                                       "relations": _loggable_relations(k.relations)})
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


def _ratio(a: float, b: float) -> float:
    return float(a / b) if b else float("nan")


def _demo_summary(score, shapes) -> dict:
    return {"keyframe_precision": _ratio(score.true_positives,
                                         score.true_positives + score.false_positives),
            "keyframe_recall": _ratio(score.true_positives, score.required_states),
            "relation_accuracy": _ratio(score.relations_correct, score.relations_judged),
            "track_id_switches": score.id_switches, "occluded_frames": score.occluded_frames,
            "shape_accuracy": _ratio(sum(shapes), len(shapes))}


def _gate_values(scores) -> dict[str, float]:
    m = _metrics(scores, len(scores), 0)
    return {k: m[k] for k in ("keyframe_precision", "keyframe_recall", "relation_accuracy")}


def _metrics(scores, demonstrations: int, images: int) -> dict[str, float]:
    s = [x for x, _ in scores]
    shapes = [ok for _, sh in scores for ok in sh]
    tp = sum(x.true_positives for x in s)
    fp = sum(x.false_positives for x in s)

    def mean_cm(attr: str) -> float:
        values = [v for x in s for v in getattr(x, attr)]
        return 100.0 * float(np.mean(values)) if values else float("nan")

    delays = [d for x in s for d in x.delays]
    frames = images
    return {
        "keyframe_precision": _ratio(tp, tp + fp),
        "keyframe_recall": _ratio(tp, sum(x.required_states for x in s)),
        "relation_accuracy": _ratio(sum(x.relations_correct for x in s),
                                    sum(x.relations_judged for x in s)),
        "track_id_switches": float(sum(x.id_switches for x in s)),
        "occluded_frames": float(sum(x.occluded_frames for x in s)),
        "demonstrations": float(demonstrations),
        "frames": float(frames),
        "frames_per_demonstration": float(frames / max(demonstrations, 1)),
        "task_points_true": float(sum(x.required_states for x in s)),
        "task_points_detected": float(tp + fp),
        "keyframe_delay_frames": float(np.median(delays)) if delays else float("nan"),
        "step_kind_accuracy": _ratio(sum(x.kinds_correct for x in s),
                                     sum(x.kinds_judged for x in s)),
        "depth_relation_accuracy": _ratio(sum(x.depth_correct for x in s),
                                          sum(x.depth_judged for x in s)),
        "absolute_position_error_cm": mean_cm("absolute_errors_m"),
        "position_error_cm": mean_cm("position_errors_m"),
        "shape_accuracy": _ratio(sum(shapes), len(shapes)),
        "motion_state_accuracy": _ratio(sum(x.states_correct for x in s),
                                        sum(x.states_judged for x in s)),
        "hand_error_cm": mean_cm("hand_errors_m"),
        "relations_judged": float(sum(x.relations_judged for x in s)),
        "images_rendered": float(2 * frames),
    }


def _loggable_relations(relations: dict) -> list[dict]:
    """Relations as objects for the log ([{name: viewer, relations: [{subject, relation,
    objects}]}]): Foxglove's schema parser cannot describe the product's lists of lists, and
    viewer names are data, not fields."""
    out = []
    for viewer, items in relations.items():
        rows = []
        for subject, relation, *rest in items:
            objects = [o for r in rest for o in (r if isinstance(r, (list, tuple)) else [r])]
            rows.append({"subject": subject, "relation": relation, "objects": objects})
        out.append({"name": viewer, "relations": rows})
    return out


def _loggable_description(description: dict) -> dict:
    """The product's description with its name-keyed objects as lists of {name, ...}."""
    points = [{**point, "relations": _loggable_relations(point["relations"]),
               "positions_m": named(point.get("positions_m", {}), "position_m"),
               "absolute_m": [{"name": obj, "viewers": named(where, "xy_m")}
                              for obj, where in point.get("absolute_m", {}).items()]}
              for point in description.get("task_points", [])]
    return {**description, "viewers": named(description.get("viewers", {}), "yaw_rad"),
            "task_points": points}
