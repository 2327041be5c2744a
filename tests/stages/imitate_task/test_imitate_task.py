"""Stage `imitate_task`: the placement planner on scripted key points (a swap, an absolute
step, the demonstrator's viewpoint) and one short scripted task reproduced in the simulator."""

import numpy as np
import pytest

from devstages.testing import run_single_stage
from devstages.imitation.placement import (Clearance, PlanRules, Region, correspondence,
                                           plan_all, plan_step, reproduced, robot_displacement,
                                           sample_layout, stated, target_slots)
from devstages.imitation.relations import ROBOT, across_the_table, describe
from devstages.imitation.demo_truth import truth_from_layouts
from devstages.imitation.task_description import TaskDescription
from devstages.stages.imitate_task.pick import DeferredMemory
from grasp_fixtures import kinematic_arm_head_map

RULES = PlanRules()
REGION = Region((0.22, 0.34), (-0.30, -0.02))


def _relations(layout, viewer):
    return [r.as_list() for r in describe({n: np.array(p) for n, p in layout.items()}, viewer,
                                          0.03)]


def test_a_swap_from_a_left_of_b_to_b_left_of_a_is_planned():
    before = {"A": np.array([0.28, -0.10]), "B": np.array([0.28, -0.22])}
    wanted = target_slots(_relations({"A": (0.5, -0.2), "B": (0.5, -0.1)}, ROBOT), ["A", "B"])
    assert wanted[("lateral", "A", "B")] == "-"  # B left of A
    assert reproduced(before, wanted, RULES.kinds, 0.03) == (0, 1)
    plan = plan_step(before, wanted, {"A": np.array([0.28, -0.30])}, ["A"], REGION, RULES)
    assert plan is not None and set(plan) == {"A"}
    after = {**before, **plan}
    assert reproduced(after, wanted, RULES.kinds, 0.03, RULES.band_m) == (1, 1)
    assert np.linalg.norm(after["A"] - after["B"]) >= RULES.min_distance_m


def test_an_absolute_step_keeps_the_relations_and_the_displacement():
    start = {"A": np.array([0.26, -0.08]), "B": np.array([0.30, -0.25])}
    wanted = target_slots(_relations(start, ROBOT), ["A", "B"])
    preferred = {"A": start["A"] + np.array([0.03, -0.04])}
    plan = plan_step(start, wanted, preferred, ["A"], REGION, RULES)
    assert plan is not None
    assert np.linalg.norm(plan["A"] - preferred["A"]) <= 0.011  # the grid's half-diagonal
    assert reproduced({**start, **plan}, wanted, RULES.kinds, 0.03) == (1, 1)


def test_the_demonstrators_left_becomes_the_robots_left():
    demo = across_the_table()
    # the demonstrator moves an object to its left: towards the robot's -y
    assert np.allclose(robot_displacement([0.0, -0.05], demo), [0.0, 0.05])
    assert np.allclose(robot_displacement([0.0, -0.05], ROBOT), [0.0, -0.05])
    # and one away from the demonstrator (towards the robot) goes away from the robot
    assert np.allclose(robot_displacement([-0.04, 0.0], demo), [0.04, 0.0])
    layout = {"A": (0.5, -0.2), "B": (0.5, 0.0)}  # A on the demonstrator's left
    wanted = target_slots(_relations(layout, demo), ["A", "B"])
    assert stated(wanted) == {("lateral", "A", "B"): "+"}  # so A left of B for the robot too


def test_a_set_up_layout_makes_the_first_key_point_hold_and_objects_correspond():
    wanted = target_slots(_relations({"A": (0.5, -0.2), "B": (0.5, 0.0), "C": (0.45, 0.2)},
                                     across_the_table()), ["A", "B", "C"])
    layout = sample_layout(np.random.default_rng(3), ["A", "B", "C"], wanted, REGION, RULES)
    right, judged = reproduced(layout, stated(wanted), RULES.kinds, 0.03, RULES.band_m)
    assert right == judged > 0
    own = [{"colour": "green", "shape": "box"}, {"colour": "red", "shape": "sphere"}]
    described = [{"name": "red sphere", "colour": "red", "shape": "sphere"},
                 {"name": "blue box", "colour": "blue", "shape": "box"}]
    assert correspondence(described, own) == {"red sphere": 1, "blue box": 0}


def test_two_moves_are_ordered_so_the_first_does_not_land_on_the_seconds_place():
    """A pair plan is executed one object at a time: the first must be put down clear of where
    the second still is (else the hand knocks it away)."""
    current = {"A": np.array([0.28, -0.20]), "B": np.array([0.28, -0.10])}
    final = {"A": np.array([0.28, -0.10]), "B": np.array([0.28, -0.20])}  # a swap
    from devstages.imitation.placement import _feasible_order
    assert _feasible_order(current, final, ["A", "B"], RULES) is None  # no order is clear
    final = {"A": np.array([0.28, -0.10]), "B": np.array([0.28, -0.30])}
    assert _feasible_order(current, final, ["A", "B"], RULES) == ["B", "A"]
    wanted = target_slots(_relations({"A": (0.5, -0.05), "B": (0.5, -0.2), "C": (0.5, 0.1)},
                                     ROBOT), ["A", "B", "C"])
    start = {"A": np.array([0.26, -0.30]), "B": np.array([0.26, -0.04]),
             "C": np.array([0.26, -0.17])}
    plan = plan_step(start, wanted, {}, ["A"], REGION, RULES)
    assert plan is not None
    layout = dict(start)
    for name, xy in plan.items():  # in the plan's order, every put-down is clear
        layout[name] = xy
        others = [q for n, q in layout.items() if n != name]
        assert all(np.linalg.norm(xy - q) >= RULES.min_distance_m for q in others)
    right, judged = reproduced(layout, wanted, RULES.kinds, 0.03)
    assert right == judged > 0


def test_a_row_reversed_needs_every_object_moved_and_plan_all_orders_the_moves():
    wanted = stated(target_slots(_relations({"A": (0.5, -0.25), "B": (0.5, -0.15),
                                             "C": (0.5, -0.05)}, ROBOT), ["A", "B", "C"]))
    start = {"A": np.array([0.30, -0.04]), "B": np.array([0.30, -0.16]),
             "C": np.array([0.30, -0.28])}
    region = Region((0.25, 0.34), (-0.30, -0.02))  # the stage's default side of the table
    assert plan_step(start, wanted, {}, ["A"], region, RULES) is None  # two moves cannot
    plan = plan_all(start, wanted, region, RULES, np.random.default_rng(0))
    assert plan is not None and set(plan) == {"A", "B", "C"}
    layout = dict(start)
    for name, xy in plan.items():
        layout[name] = xy
        assert all(np.linalg.norm(xy - q) >= RULES.min_distance_m
                   for n, q in layout.items() if n != name)
    right, judged = reproduced(layout, wanted, RULES.kinds, 0.03)
    assert right == judged == len(wanted)


def test_the_hands_keep_out_follows_the_approach_direction():
    """Beside the object (across the approach) the open jaws and the palm need room; far ahead
    of it (beyond the jaw tips) a neighbour is out of the way; the frame turns with the yaw."""
    c = Clearance(side_m=0.085, ahead_m=0.05, near_behind_m=0.065, trail_m=0.065,
                  trail_side_m=0.05, yaw_nodes=((0.28, -0.2, 0.0), (0.28, -0.04, np.pi / 4)))
    obj = np.array([0.28, -0.2])
    assert c.blocks(obj, obj + [0.0, 0.07])        # beside: in the open jaws' way
    assert not c.blocks(obj, obj + [0.0, 0.09])    # beyond the palm's side
    assert not c.blocks(obj, obj + [0.06, 0.0])    # ahead, beyond the jaw tips
    assert c.blocks(obj, obj + [-0.05, 0.0])       # behind: under the palm
    turned = np.array([0.28, -0.04])               # there the hand points 45 deg to the left
    assert not c.blocks(turned, turned + 0.06 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)]))
    assert c.blocks(turned, turned + [0.06, 0.0])  # straight ahead is beside the jaws there


def test_the_wrists_way_in_behind_the_object_is_kept_clear_too():
    """With the trail (the pre-grasp point and the wrist behind the object) a neighbour 9 cm
    straight behind is in the way; without it (trail = near_behind) it is not."""
    obj = np.array([0.30, -0.15])
    behind = obj + [-0.09, 0.0]
    with_trail = Clearance(0.085, 0.05, 0.065, 0.11, 0.05, yaw_nodes=((0.30, -0.15, 0.0),))
    no_trail = Clearance(0.085, 0.05, 0.065, 0.065, 0.05, yaw_nodes=((0.30, -0.15, 0.0),))
    assert with_trail.blocks(obj, behind) and not no_trail.blocks(obj, behind)
    assert not with_trail.blocks(obj, obj + [-0.12, 0.0])  # beyond the trail


def test_a_repair_leaves_an_object_the_hand_could_not_pick_where_it_is():
    """A pick of A failed (the jaws closed on nothing): the re-plan keeps A fixed and moves B
    instead, when that also makes the key point hold."""
    start = {"A": np.array([0.28, -0.10]), "B": np.array([0.28, -0.22])}
    wanted = target_slots(_relations({"A": (0.5, -0.2), "B": (0.5, -0.1)}, ROBOT), ["A", "B"])
    plan = plan_step(start, wanted, {}, ["A"], REGION, RULES)
    assert plan is not None and set(plan) == {"A"}
    repair = plan_step(start, wanted, {}, ["A"], REGION, RULES, fixed=("A",))
    assert repair is not None and set(repair) == {"B"}
    assert reproduced({**start, **repair}, wanted, RULES.kinds, 0.03, RULES.band_m) == (1, 1)
    # nothing can move when every object is fixed
    assert plan_step(start, wanted, {}, ["A"], REGION, RULES, fixed=("A", "B")) is None


def test_a_reversed_row_with_no_room_to_pass_puts_one_object_aside_first():
    """Three objects to reverse (blue left of green left of red) under the hand's keep-out with
    the forearm's trail: no order of one move per object gets there; with `park` one object is
    put aside first, and every move lands clear of the others where they are then."""
    start = {"red sphere": np.array([0.256, -0.088]), "green box": np.array([0.267, -0.278]),
             "blue cylinder": np.array([0.294, -0.186])}
    wanted = {("lateral", "blue cylinder", "green box"): "+",
              ("lateral", "blue cylinder", "red sphere"): "+",
              ("lateral", "green box", "red sphere"): "+",
              ("between", "green box", "blue cylinder", "red sphere"): "yes"}
    region = Region((0.25, 0.34), (-0.30, -0.02))
    rules = PlanRules(clearance=Clearance(0.085, 0.05, 0.065, 0.165, 0.055,
                                          yaw_nodes=((0.3, -0.15, 0.3),)))
    assert plan_all(start, wanted, region, rules, np.random.default_rng(0)) is None
    moves = plan_all(start, wanted, region, rules, np.random.default_rng(0), park=True)
    assert isinstance(moves, list) and len(moves) == 4
    assert moves[0][0] == moves[-1][0]  # the one put aside goes to its place last
    layout = dict(start)
    for name, xy in moves:
        layout[name] = np.asarray(xy)
        assert all(not rules.clearance.blocks(layout[name], q)
                   and not rules.clearance.blocks(q, layout[name])
                   for n, q in layout.items() if n != name)
    assert reproduced(layout, wanted, rules.kinds, 0.03, rules.band_m) == (4, 4)


def test_a_jacobian_is_remembered_only_after_a_grasp_that_held():
    stored = []

    class Memory:
        def __len__(self):
            return len(stored)

        def recall(self, key):
            return None

        def store(self, key, jacobian):
            stored.append(key)

    memory = DeferredMemory(Memory())
    memory.store([1, 2, 3], np.eye(4, 3))
    assert stored == []
    memory.discard()  # the grasp did not hold
    memory.commit()
    assert stored == []
    memory.store([1, 2, 3], np.eye(4, 3))
    memory.commit()  # it held
    assert len(stored) == 1


# ---- one scripted task in the simulator ---------------------------------------------------------
SCENE = {"table": True, "image": {"width_px": 96, "height_px": 72},
         "objects": [{"name": "ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
                      "position_m": [0.3, -0.15, 0.0]},
                     {"name": "block", "shape": "box", "colour": "green", "size_m": 0.04,
                      "position_m": [0.3, -0.25, 0.0]}],
         "demonstrator": {"shoulder_m": [0.80, 0.0, 0.85], "rest_hand_m": [0.62, 0.0, 0.72]}}


def _swap_description() -> TaskDescription:
    """Demonstrator's view: red left of green, then green left of red (a swap), then an
    absolute move of the red ball 5 cm to the demonstrator's left (no ordering changed)."""
    demo = across_the_table()
    layouts = [{"red sphere": (0.48, -0.12), "green box": (0.48, 0.04)},
               {"red sphere": (0.48, 0.16), "green box": (0.48, 0.04)},
               {"red sphere": (0.48, 0.11), "green box": (0.48, 0.04)}]
    points = []
    for k, layout in enumerate(layouts):
        points.append({"index": k, "frame": 10 * k, "time_s": float(k),
                       "step": ("initial", "relational", "absolute")[k],
                       "moved": [] if k == 0 else ["red sphere"],
                       "positions_m": {n: [x, y, 0.655] for n, (x, y) in layout.items()},
                       "relations": {v.name: _relations(layout, v) for v in (demo, ROBOT)},
                       "absolute_m": {}})
    # what the demonstrator truly did: the same layouts, with the scene's objects
    truth = truth_from_layouts([{"ball": v["red sphere"], "block": v["green box"]}
                                for v in layouts],
                               [{"name": "ball", "colour": "red", "shape": "sphere"},
                                {"name": "block", "colour": "green", "shape": "box"}],
                               demo.yaw_rad, 0.03, [10 * k for k in range(len(layouts))])
    return TaskDescription([{
        "viewers": {"robot": 0.0, "demonstrator": demo.yaw_rad}, "margin_m": 0.03, "frames": 30,
        "objects": [{"name": "red sphere", "colour": "red", "shape": "sphere", "track": 0},
                    {"name": "green box", "colour": "green", "shape": "box", "track": 1}],
        "task_points": points}], [truth])


@pytest.fixture(scope="module")
def swap_run(tmp_path_factory):
    products = {"arm_head_map": kinematic_arm_head_map(samples=300),
                "task_description": _swap_description()}
    # (the experimenter's set-up kept off the region's near edge, where the forearm passes)
    return run_single_stage("imitate_task", {"tasks": 1, "align_tolerance_px": 1.0,
                                             "layout_x_m": [0.27, 0.32]},
                            scene=SCENE, out_dir=tmp_path_factory.mktemp("imitate_task"),
                            products=products, gate={"tasks": {"min": 1}})


def test_a_scripted_swap_is_reproduced_and_checked(swap_run):
    m = swap_run.metrics
    assert m["tasks"] == 1 and m["steps"] == 2 and m["initial_point_rate"] == 1.0
    assert m["relational_step_success_rate"] == 1.0   # B left of A now holds (truth)
    # (the absolute step's ball lies at the region's right edge, where the hand may touch it
    # early and try again: most picks hold, every one put down stays)
    assert m["picks"] >= 2 and m["pick_success_rate"] >= 0.7 and m["place_stay_rate"] == 1.0
    assert m["self_check_agreement"] == 1.0            # its own re-mapping agreed with the truth
    assert (swap_run.out_dir / "plots" / "imitate_task_tasks.png").exists()


def test_every_logged_message_is_one_foxgloves_json_schema_parser_can_describe(swap_run):
    """No list of lists on any of the stage's topics (the region's cells, a plan's moves): the
    open-source Foxglove/Lichtblick parser rejects a schema whose array items are arrays."""
    import json

    from mcap.reader import make_reader

    def nested(value, path):
        if isinstance(value, list):
            for item in value:
                if isinstance(item, list):
                    yield path + "[]"
                yield from nested(item, path + "[]")
        elif isinstance(value, dict):
            for key, item in value.items():
                yield from nested(item, f"{path}.{key}")

    topics, found = set(), set()
    with open(swap_run.out_dir / "run.mcap", "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if schema is not None and schema.encoding == "jsonschema":
                topics.add(channel.topic)
                found |= {(channel.topic, p) for p in nested(json.loads(message.data), "$")}
    assert {"/imitate_task/region", "/imitate_task/plan", "/imitate_task/pick"} <= topics
    assert not found


def test_an_absolute_step_moves_the_demonstrated_object_by_the_demonstrated_displacement(
        swap_run):
    m = swap_run.metrics
    assert m["absolute_step_success_rate"] == 1.0 and m["steps_not_attempted"] == 0
    assert m["absolute_step_error_cm"] < 2.0


def test_the_robot_waits_for_the_partners_turn(swap_run):
    m = swap_run.metrics
    assert m["turns_seen_rate"] == 1.0 and m["turn_overlap_s"] == 0.0
    assert 0.0 < m["response_latency_s"] < 2.0


def test_the_gate_fails_when_the_robot_cannot_hold_an_object(tmp_path):
    """The same scripted task with touch sensors that never feel a grasp (an absurd threshold):
    nothing is carried, the swap is not reproduced, the default gate fails."""
    products = {"arm_head_map": kinematic_arm_head_map(samples=300),
                "task_description": _swap_description()}
    run = run_single_stage("imitate_task", {"tasks": 1, "align_tolerance_px": 1.0,
                                            "touch_threshold_n": 1e6, "pick_retries": 0,
                                            "corrections": 0, "turn_taking": False},
                           scene=SCENE, out_dir=tmp_path, products=products)
    assert not run.passed
    assert run.metrics["task_success_rate"] == 0.0
    assert run.metrics["pick_success_rate"] == 0.0
