"""Stage `observe_task` on short scripted demonstrations in the simulator: a swap of two objects
is reported from both points of view, a move that changes no ordering is recorded as absolute,
covered objects keep their tracks, and the gate fails when the robot misses the task points."""

from pathlib import Path

import numpy as np
import pytest

from devstages.testing import run_single_stage
from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.imitation.relations import ROBOT, Viewer
from devstages.imitation.scoring import score_demonstration
from devstages.perception.multi_tracker import TrackerParams
from devstages.sim.scene_config import (COLOURS, DemonstratorConfig, ObjectConfig, SceneConfig)
from devstages.sim.world import World
from devstages.stages.observe_task.stage import (WATCHED_COLOURS, ObserveTaskParams,
                                           ObserveTaskStage)

BALTAZAR = Path(__file__).resolve().parents[3] / "robots" / "baltazar"
OBJECTS = (ObjectConfig(name="red_ball", shape="sphere", colour="red", size_m=0.05,
                        position_m=(0.48, 0.12, 0.0)),
           ObjectConfig(name="green_block", shape="box", colour="green", size_m=0.04,
                        position_m=(0.54, -0.04, 0.0)))
HOLD = {"action": "pause", "duration_s": 0.8}
SCRIPT = [HOLD,
          {"action": "pick", "object": "red_ball"}, {"action": "place", "position_m": [0.48, -0.15]},
          {"action": "rest"}, HOLD,  # red goes from the robot's left of green to its right
          {"action": "pick", "object": "green_block"},
          {"action": "place", "position_m": [0.57, 0.08]},  # farther, same orderings
          {"action": "rest"}, HOLD]


class _Ctx:
    label = "observe_task"

    def __init__(self, world):
        self.world = world

    def log(self, *args):
        pass

    def log_images(self, *args):
        pass


@pytest.fixture(scope="module")
def watched():
    scene = SceneConfig(objects=OBJECTS, demonstrator=DemonstratorConfig())
    with World.open(scene, BALTAZAR, seed=0) as world:
        ctx = _Ctx(world)
        stage = ObserveTaskStage(ObserveTaskParams(), ctx)
        stage._prepare(ctx)
        world.demonstrator.play(SCRIPT)
        steps = int(round(0.0875 / world.dt_s))
        dt = steps * world.dt_s
        observer = TaskObserver(ObserverParams(dt_s=dt, tracker=TrackerParams(dt_s=dt)),
                                {c: COLOURS[c] for c in WATCHED_COLOURS}, COLOURS["skin"],
                                {e: world.camera_intrinsics(e) for e in ("left", "right")},
                                shirt_rgb=COLOURS["shirt"], table_rgb=COLOURS["table"])
        truth, seen, _, _ = stage._watch(ctx, observer, steps, 0)
        score, _, names = score_demonstration(
            truth, seen, observer.key_points, observer.viewers, dt_s=dt, margin_m=0.03,
            true_viewers=(Viewer("demonstrator", world.truth.demonstrator_yaw_rad()), ROBOT),
            colours={o.name: o.colour for o in OBJECTS},
            band_m=0.01, change_m=0.03, required_frames=6, tolerance=3)
        yield observer.description(), score, names


def _left_of(point, viewer):
    return {(a.split()[0], b.split()[0]) for a, rel, b, *_ in point["relations"][viewer]
            if rel == "left of"}


def test_a_swap_is_reported_from_both_points_of_view(watched):
    description, score, _ = watched
    points = description["task_points"]
    assert [p["step"] for p in points] == ["initial", "relational", "absolute"]
    assert _left_of(points[0], "robot") == {("red", "green")}
    assert _left_of(points[0], "demonstrator") == {("green", "red")}
    assert _left_of(points[1], "robot") == {("green", "red")}
    assert _left_of(points[1], "demonstrator") == {("red", "green")}
    assert score.true_positives == 3 and score.false_positives == 0
    assert score.relations_correct == score.relations_judged > 0


def test_a_move_that_changes_no_ordering_is_recorded_by_its_absolute_position(watched):
    description, score, _ = watched
    step = description["task_points"][2]
    assert [m.split()[0] for m in step["moved"]] == ["green"]
    (name, where), = step["absolute_m"].items()
    assert name.startswith("green")
    assert np.linalg.norm(np.array(where["robot"]) - [0.57, 0.08]) < 0.03
    assert _left_of(step, "robot") == _left_of(description["task_points"][1], "robot")
    assert score.kinds_correct == score.kinds_judged == 2


def test_objects_covered_by_the_hand_keep_their_tracks(watched):
    description, score, names = watched
    assert score.occluded_frames > 5  # the hand did pass in front of objects
    assert score.id_switches == 0
    assert sorted(names.values()) == ["green_block", "red_ball"]
    assert len(description["objects"]) == 2


def test_the_gate_fails_when_task_points_are_missed(tmp_path):
    scene = {"objects": [o.__dict__ for o in OBJECTS], "demonstrator": {}}
    scene["objects"] = [{k: (list(v) if isinstance(v, tuple) else v) for k, v in o.items()}
                        for o in scene["objects"]]
    # a detector that wants 30 quiet frames in a row never sees a hold that long
    result = run_single_stage("observe_task", {"demonstrations": 1, "moves": 1,
                                               "same_colour_demonstrations": 0,
                                               "confirm_frames": 30},
                              scene=scene, seed=3, out_dir=tmp_path)
    assert not result.passed
    assert result.metrics["keyframe_recall"] == 0.0
    assert result.metrics["task_points_true"] >= 2


def test_the_still_head_is_read_through_the_encoder_noise():
    """Stereo depth is the vergence angle: with encoder noise 0.01 rad, a demonstration that
    began from one head reading put its first key point's objects 6-20 cm off and its first
    relations wrong (noise-extreme seed 0: relation_accuracy 0.83). The head is held still for
    the whole stage, so its readings are averaged from before the first demonstration on."""
    from devstages.control.gaze_loop import EYES, NECK
    scene = SceneConfig(objects=OBJECTS, demonstrator=DemonstratorConfig(),
                        encoder_noise_rad=0.01)
    with World.open(scene, BALTAZAR, seed=0) as world:
        ctx = _Ctx(world)
        stage = ObserveTaskStage(ObserveTaskParams(), ctx)
        stage._prepare(ctx)
        truth = world.truth.joint_state()
        for group in (NECK, EYES):
            true_q = truth[group]
            # 120 readings: std 0.0009 rad, against 0.01 for one
            assert np.abs(stage._head.mean()[group] - true_q).max() < 0.003, group


def test_two_objects_painted_one_colour_keep_their_identities(tmp_path):
    """The experimenter paints both objects one colour; the demonstrator, seated turned, moves
    them (the hand passing in front): no identity switch against the truth, the relations
    scored with the true viewpoint still hold, and the viewpoint was estimated, not given."""
    scene = {"objects": [{k: (list(v) if isinstance(v, tuple) else v)
                          for k, v in o.__dict__.items()} for o in OBJECTS],
             "demonstrator": {"shoulder_m": [0.80, 0.0, 0.85], "rest_hand_m": [0.62, 0.0, 0.72]}}
    result = run_single_stage("observe_task", {"demonstrations": 1,
                                               "same_colour_demonstrations": 1, "moves": 2,
                                               "seat_turn_deg": [-25.0, -15.0]},
                              scene=scene, seed=4, out_dir=tmp_path)
    m = result.metrics
    assert m["objects_sharing_colour"] == 2 and m["same_colour_demonstrations"] == 1
    assert m["track_id_switches"] == 0
    assert m["same_colour_relation_accuracy"] >= 0.95
    assert m["viewpoint_error_deg"] < 3.0
    assert m["keyframe_recall"] >= 0.9
