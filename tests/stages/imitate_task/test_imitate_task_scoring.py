"""Stage `imitate_task` scored against the demonstration's truth, not the robot's plan or
description: the demonstrated object must move by the demonstrated displacement (in the robot's
frame), another object moved instead or a lift-and-put-back fails, relations come from what the
demonstrator truly did, and a step the robot's description missed is not attempted."""

from types import SimpleNamespace

import numpy as np

from devstages.imitation.demo_truth import (align_key_points, demonstrated_displacement,
                                            demonstration_truth)
from devstages.imitation.relations import across_the_table
from devstages.imitation.scoring import TruthState
from devstages.imitation.task_description import TaskDescription
from devstages.stages.imitate_task.layout import setup_trial_layout
from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.scoring import TaskScorer

OBJECTS = [{"name": "ball", "colour": "red", "shape": "sphere"},
           {"name": "block", "colour": "green", "shape": "box"},
           {"name": "can", "colour": "blue", "shape": "cylinder"}]


def _truth():
    """Three true states (robot's world frame; the demonstrator faces it, its left is the
    robot's -y): ball, block, can from the demonstrator's left to its right; an absolute move
    of the ball 6 cm to the demonstrator's right (robot's +y in the world: no ordering
    changed); then the can to the demonstrator's far left (a relational step)."""
    states = [{"ball": (0.48, -0.12), "block": (0.50, 0.10), "can": (0.47, 0.25)},
              {"ball": (0.48, -0.06), "block": (0.50, 0.10), "can": (0.47, 0.25)},
              {"ball": (0.48, -0.06), "block": (0.50, 0.10), "can": (0.45, -0.15)}]
    frames = [(10 * k, 10 * k + 5) for k in range(len(states))]
    true_states = [TruthState(a, b, b - a + 1, {n: np.array([*xy, 0.65]) for n, xy in s.items()},
                              required=True) for s, (a, b) in zip(states, frames)]
    return demonstration_truth(true_states, OBJECTS, np.pi, 0.03)


def _td(truth, key_frames=(0, 10, 20)):
    points = [{"index": k, "frame": f, "step": "x", "moved": []} for k, f in enumerate(key_frames)]
    return TaskDescription([{"objects": OBJECTS, "task_points": points}], [truth])


def _step(index, before, after, planned=True):
    return {"index": index, "planned": planned,
            "true_before_m": {n: list(v) for n, v in before.items()},
            "true_after_m": {n: list(v) for n, v in after.items()}}


# the robot's side, the true first state holding from its own view (its left: +y)
START = {"ball": (0.30, -0.05), "block": (0.29, -0.25), "can": (0.31, -0.34)}


def _moved(layout, name, delta):
    out = dict(layout)
    out[name] = tuple(np.add(layout[name], delta))
    return out


def _score(steps, td=None, final=None):
    td = td or _td(_truth())
    scorer = TaskScorer(ImitateTaskParams())
    return scorer.score_demonstration(td, 0, td.demonstrations[0]["task_points"], steps,
                                      final)["true_steps"]


def test_the_truth_record_knows_each_steps_kind_and_mover():
    truth = _truth()
    assert [s["step"] for s in truth["states"]] == ["initial", "absolute", "relational"]
    assert truth["states"][1]["moved"] == ["ball"] and truth["states"][2]["moved"] == ["can"]
    # 6 cm to the demonstrator's right (world +y) is 6 cm to the robot's right (-y)
    assert np.allclose(demonstrated_displacement(truth, 1, "ball"), [0.0, -0.06], atol=1e-6)


def test_the_demonstrated_displacement_passes_and_its_error_is_measured():
    after = _moved(START, "ball", (0.005, -0.06))
    rec = _score([_step(1, START, after)])[0]
    assert rec["kind"] == "absolute" and rec["attempted"] and rec["ok"]
    assert abs(rec["error_m"] - 0.005) < 1e-6


def test_an_absolute_step_that_moves_another_object_fails():
    after = _moved(START, "block", (0.0, -0.08))  # the block moved instead of the ball
    rec = _score([_step(1, START, after)])[0]
    assert not rec["ok"] and rec["error_m"] > 0.05 and rec["others_moved_m"] > 0.07


def test_a_lift_and_put_back_fails():
    after = _moved(START, "ball", (0.004, -0.003))
    rec = _score([_step(1, START, after)])[0]
    assert not rec["ok"] and rec["error_m"] > 0.05


def test_the_right_move_with_a_neighbour_knocked_away_fails():
    after = _moved(_moved(START, "ball", (0.0, -0.06)), "can", (-0.03, 0.0))
    rec = _score([_step(1, START, after)])[0]
    assert rec["error_m"] < 1e-6 and not rec["ok"]


def test_relations_come_from_what_the_demonstrator_truly_did():
    """At the third true state the can is on the demonstrator's far left (the robot's +y end
    of the row). A layout with the can still at the other end fails, whatever the robot's
    description said; with the can at the robot's left end it passes."""
    s1 = _moved(START, "ball", (0.0, -0.06))
    steps_wrong = [_step(1, START, s1), _step(2, s1, s1)]
    steps_right = [_step(1, START, s1), _step(2, s1, dict(s1, can=(0.31, -0.04)))]
    assert not _score(steps_wrong)[1]["ok"]
    rec = _score(steps_right)[1]
    assert rec["kind"] == "relational" and rec["ok"] and rec["judged"] > 0


def test_a_step_missing_from_the_description_is_not_attempted_and_fails():
    td = _td(_truth(), key_frames=(0, 20))  # the absolute step's key point was not seen
    s1 = dict(START, can=(0.31, -0.04))
    recs = _score([_step(1, START, s1)], td=td)
    assert [r["attempted"] for r in recs] == [False, False]
    assert not any(r["ok"] for r in recs)


def test_key_points_align_to_the_true_states_by_frame():
    truth = _truth()
    points = [{"frame": 2}, {"frame": 13}, {"frame": 40}, {"frame": 24}]
    assert align_key_points(truth, points, 3) == {0: 0, 1: 1, 3: 2}


def test_the_experimenters_layout_holds_the_true_first_state_and_room_for_the_move():
    truth = _truth()
    params = ImitateTaskParams()
    scorer = TaskScorer(params)
    for seed in range(5):
        layout = setup_trial_layout(np.random.default_rng(seed), truth, params)
        assert all(params.layout_y_m[0] - 1e-9 <= xy[1] <= params.layout_y_m[1] + 1e-9
                   for xy in layout.values())
        right, judged = scorer._score_relations(layout, truth, 0)
        assert right == judged > 0
        end = layout["ball"] + demonstrated_displacement(truth, 1, "ball")
        assert params.region_y_m[0] - 1e-9 <= end[1] <= params.region_y_m[1] + 1e-9
        assert all(np.linalg.norm(end - layout[n]) >= params.layout_spacing_m
                   for n in ("block", "can"))


def test_the_truth_is_saved_with_the_description(tmp_path):
    td = _td(_truth())
    back = TaskDescription.load(td.save(tmp_path / "td"))
    assert back.truth == [_truth()] and back.demonstrations == td.demonstrations
    assert "truth" not in TaskDescription(td.demonstrations).save(tmp_path / "bare").read_text()


def test_a_description_without_its_truth_cannot_be_scored():
    import pytest
    with pytest.raises(ValueError, match="no truth"):
        TaskScorer(ImitateTaskParams()).scored_demonstrations(
            TaskDescription([{"objects": OBJECTS, "task_points": []}]))


def test_an_absolute_plan_moves_only_the_demonstrated_object_to_its_displacement():
    """The robot's plan of an absolute step: only the mover moves (any other object moved
    spoils the positions to mimic), and the hand's roomiest keep-out does not push it off the
    demonstrated place when a tighter one reaches it."""
    from devstages.imitation.placement import Region
    from devstages.stages.imitate_task.keepout import KeepOut
    from devstages.stages.imitate_task.planning import StepPlanner
    from devstages.stages.imitate_task.stage import StepLedger

    params = ImitateTaskParams()
    region = Region((0.25, 0.34), (-0.34, -0.02))
    planner = StepPlanner(params, region, KeepOut(params, ((0.3, -0.2, 0.3),)))
    own = {"A": np.array([0.30, -0.30]), "B": np.array([0.34, -0.13]),
           "C": np.array([0.26, -0.04])}
    wanted = {("lateral", "A", "B"): "-", ("lateral", "B", "C"): "-"}
    preferred = {"A": own["A"] + np.array([0.0, 0.08])}  # 8 cm to its left, 9 cm from B
    point = {"step": "absolute", "moved": ["A"]}
    fixed = StepLedger().keep(point, ["A"], own)
    assert fixed == ("B", "C")
    plan = planner.plan(own, wanted, wanted, preferred, ["A"], np.random.default_rng(0), fixed)
    assert plan is not None and set(plan) == {"A"}
    # B's keep-out leaves no place within absolute_check_m of it: the nearest any keep-out
    # reaches (1.4 cm off; the roomiest's is 2.2 cm off)
    assert np.linalg.norm(plan["A"] - preferred["A"]) < 0.015


def test_a_relational_plan_leaves_room_for_the_next_absolute_step():
    """A to the left of B, next A 10 cm farther left (absolute): the demonstrated displacement
    would put A at the region's left edge now, leaving no room for the next move; with the
    look ahead A stops where the next move still lands on the region."""
    from devstages.imitation.placement import Region
    from devstages.stages.imitate_task.keepout import KeepOut
    from devstages.stages.imitate_task.planning import StepPlanner

    params = ImitateTaskParams()
    region = Region((0.25, 0.34), (-0.34, -0.02))
    planner = StepPlanner(params, region, KeepOut(params, ((0.3, -0.2, 0.3),)))
    own = {"A": np.array([0.30, -0.30]), "B": np.array([0.30, -0.20])}
    wanted = {("lateral", "A", "B"): "+"}
    preferred = {"A": np.array([0.30, -0.02])}
    room = ("A", np.array([0.0, 0.10]))
    rng = np.random.default_rng(0)
    test = planner.room_for(*room)
    blind = planner.plan(own, wanted, wanted, preferred, ["A"], rng)
    assert blind is not None and not test({**own, **blind})
    ahead = planner.plan(own, wanted, wanted, preferred, ["A"], rng, room=room)
    assert ahead is not None and test({**own, **ahead})
    layout = {**own, **ahead}
    assert layout["A"][1] - layout["B"][1] >= 0.03


def test_the_look_ahead_moves_every_object_when_fewer_moves_leave_no_room():
    """A row A, B, C (A leftmost) with C at the region's right edge and C's next move 12 cm to
    the right: moving one or two objects cannot make room on a 5 cm deep side with objects 8.5
    cm apart; the look ahead then puts every object somewhere new so that C's move lands on
    the region, clear of the others, the row kept."""
    from devstages.imitation.placement import Region
    from devstages.stages.imitate_task.keepout import KeepOut
    from devstages.stages.imitate_task.planning import StepPlanner

    params = ImitateTaskParams(hand_clearance=False)
    region = Region((0.25, 0.30), (-0.34, -0.06))
    planner = StepPlanner(params, region, KeepOut(params, ((0.3, -0.2, 0.3),)))
    own = {"A": np.array([0.27, -0.10]), "B": np.array([0.27, -0.20]),
           "C": np.array([0.27, -0.30])}
    wanted = {("lateral", "A", "B"): "+", ("lateral", "A", "C"): "+",
              ("lateral", "B", "C"): "+"}
    room = ("C", np.array([0.0, -0.12]), wanted)
    test = planner.room_for(*room)
    assert not test(own)
    rng = np.random.default_rng(0)
    plan = planner.plan(own, wanted, wanted, {}, ["B"], rng, room=room)
    moves = list(plan.items()) if isinstance(plan, dict) else plan  # (name, xy) in order
    assert sorted(n for n, _ in moves) == ["A", "B", "C"]
    layout = dict(own)
    for name, xy in moves:  # one at a time: each put down clear of the others as they stand
        layout[name] = np.asarray(xy, float)
        assert all(np.linalg.norm(layout[name] - q) >= params.min_distance_m
                   for n, q in layout.items() if n != name)
    assert test(layout)
    assert layout["A"][1] > layout["B"][1] > layout["C"][1]


def test_a_first_hop_the_rectangle_cannot_hold_is_laid_out_over_the_reach():
    """The ball (the demonstrator's leftmost) hops 14 cm towards the block, changing no
    ordering: in the set-up rectangle's 7 cm depth no layout leaves its end 9 cm from the
    others with the row kept; the experimenter then lays the first state out over the robot's
    whole reach, where the hop fits."""
    from devstages.imitation.placement import Region

    states = [{"ball": (0.48, -0.12), "block": (0.50, 0.12), "can": (0.47, 0.27)},
              {"ball": (0.48, 0.02), "block": (0.50, 0.12), "can": (0.47, 0.27)}]
    true_states = [TruthState(10 * k, 10 * k + 5, 6,
                              {n: np.array([*xy, 0.65]) for n, xy in s.items()}, required=True)
                   for k, s in enumerate(states)]
    truth = demonstration_truth(true_states, OBJECTS, np.pi, 0.03)
    assert truth["states"][1]["step"] == "absolute"
    params = ImitateTaskParams()
    hop = demonstrated_displacement(truth, 1, "ball")

    def has_room(layout, reach):
        end = layout["ball"] + hop
        return reach.contains(end) and all(np.linalg.norm(end - layout[n]) >=
                                           params.layout_spacing_m for n in ("block", "can"))

    rect = Region(tuple(params.layout_x_m), tuple(params.layout_y_m))
    reach = Region((0.25, 0.34), (-0.34, -0.04))
    assert not has_room(setup_trial_layout(np.random.default_rng(0), truth, params, rect), rect)
    for seed in range(2):
        layout = setup_trial_layout(np.random.default_rng(seed), truth, params, reach)
        assert has_room(layout, reach)
        assert layout["ball"][1] > layout["block"][1] > layout["can"][1]


def test_a_step_that_changed_only_a_depth_order_is_reproduced_as_absolute():
    """The description calls a step relational when a depth order changed too; the robot
    reproduces lateral and between relations only, so a step of one mover that left all of
    those as they were is mimicked by its displacement (and looked ahead for); a step that
    swapped a left/right order stays relational."""
    from devstages.imitation.placement import Region
    from devstages.stages.imitate_task.keepout import KeepOut
    from devstages.stages.imitate_task.planning import StepPlanner

    params = ImitateTaskParams()
    planner = StepPlanner(params, Region(), KeepOut(params, ((0.3, -0.2, 0.3),)))
    rel = [["A", "left of", "B"], ["B", "right of", "A"]]
    points = [{"step": "initial", "moved": [], "positions_m": {"A": [0.5, 0.0], "B": [0.5, 0.1]},
               "relations": {"demonstrator": rel + [["A", "behind", "B"], ["B", "in front of", "A"]]}},
              {"step": "relational", "moved": ["A"], "positions_m": {"A": [0.52, -0.06],
                                                                     "B": [0.5, 0.1]},
               "relations": {"demonstrator": rel}},
              {"step": "relational", "moved": ["A"], "positions_m": {"A": [0.5, 0.2],
                                                                     "B": [0.5, 0.1]},
               "relations": {"demonstrator": [["A", "right of", "B"], ["B", "left of", "A"]]}}]
    demo = {"objects": [{"name": "A"}, {"name": "B"}], "task_points": points,
            "viewers": {"demonstrator": np.pi, "robot": 0.0}}
    assert [planner.step_kind(demo, k) for k in range(3)] == ["initial", "absolute",
                                                               "relational"]
    assert planner.next_absolute(demo, 0)[0] == "A"
    assert planner.next_absolute(demo, 1) is None
