"""Stage `imitate_task`: the room the hand gets (the keep-out's slack learned from the robot's
own placement misses) and what it does on a touch that comes before the palm is at the object
(no closing on a neighbour). Plain numpy fakes, no simulator."""

from types import SimpleNamespace

import numpy as np
import pytest

from devstages.imitation.placement import PlanRules, Region, plan_step
from devstages.stages.imitate_task.keepout import SLACK_AFTER, KeepOut
from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.pick import Picker
from devstages.stages.imitate_task.region import NODE_M


def _keep_out(**params):
    # one approach node: the hand points along +x
    return KeepOut(ImitateTaskParams(**params), yaw_nodes=((14 * NODE_M, -10 * NODE_M, 0.0),))


def _believed(seen):
    return np.asarray(seen, float)


def test_the_keep_out_widens_by_the_robots_own_placement_misses():
    room = _keep_out(keep_out_slack_m=(0.01, 0.025))
    side = room.params.keep_out_m[0]
    assert room.slack_m() == 0.01  # the prior, before it has seen its own places
    assert np.isclose(room.rule_sets[0].clearance.side_m, side + 0.01)
    assert np.isclose(room.rule_sets[1].clearance.side_m, side)  # then without the slack
    # it puts objects down and sees them 2 cm from where it meant (an object knocked 30 cm
    # away by something else does not count: the median)
    for miss, far in zip((0.02, 0.021, 0.019), (0.0, 0.30, 0.0)):
        room.own_misses({"A": np.array([0.30, -0.10])},
                         {"A": [0.30 + miss + far, -0.10]}, _believed)
    assert len(room.own_misses_m) == SLACK_AFTER
    assert np.isclose(room.slack_m(), 0.02)  # 2.0, 32.1, 1.9 cm: the median
    assert np.isclose(room.rule_sets[0].clearance.side_m, side + 0.02)
    # a robot that misses by more than `most` is capped there (the plans must still fit)
    for _ in range(5):
        room.own_misses({"A": np.zeros(2)}, {"A": [0.05, 0.0]}, _believed)
    assert np.isclose(room.slack_m(), 0.025)


def test_a_plan_with_the_slack_leaves_the_hand_more_room_and_falls_back_without_it():
    """A must go to B's left (+y): 9.5 cm beside B is fine for the keep-out without the slack
    (8.5 cm) but not with a 2 cm one: the roomiest rules put A farther away; where the table
    ends before that, the rules without the slack still find a place."""
    room = _keep_out(keep_out_slack_m=(0.02, 0.025), hand_clearance=True)
    current = {"A": np.array([0.30, -0.25]), "B": np.array([0.30, -0.10])}
    wanted = {("lateral", "A", "B"): "+"}  # A left of B
    roomy, plain = room.rule_sets[0], room.rule_sets[1]
    region = Region((0.26, 0.34), (-0.30, 0.02))
    plan = plan_step(current, wanted, {"A": np.array([0.30, -0.04])}, ["A"], region, roomy)
    assert plan is not None
    assert plan["A"][1] - current["B"][1] >= roomy.clearance.side_m - 1e-9
    narrow = Region((0.26, 0.34), (-0.30, 0.0))
    # (B stays where it is: else the planner moves both)
    assert plan_step(current, wanted, {}, ["A"], narrow, roomy, fixed=("B",)) is None
    fallback = plan_step(current, wanted, {}, ["A"], narrow, plain, fixed=("B",))
    assert fallback is not None and fallback["A"][1] - current["B"][1] < roomy.clearance.side_m


# ---- an early touch ------------------------------------------------------------------------------
class _World:
    def __init__(self):
        self.groups = {"hand": SimpleNamespace(lower_rad=np.zeros(2))}
        self.arm = np.zeros(6)

    def command_joints(self, group, q):
        pass

    def read_joints(self, group):
        return self.arm

    def touch(self):
        return {"fingers": 20.0, "thumb": 20.0}


class _Bench:
    """Where the palm is at the touch (own model) is what the fake servo makes it."""

    def __init__(self, world, objects_seen, palm_at_touch):
        self.world, self.seen, self.palm = world, list(objects_seen), palm_at_touch
        self.closed = self.withdrawn = self.physics_steps = 0
        self.family = SimpleNamespace(posture=lambda s: s)
        self.hand_chain = SimpleNamespace(position=lambda q: self.palm, pose=self._pose)
        self.gains = None

    def _pose(self, q):
        pose = np.eye(4)
        pose[:3, 3] = self.palm
        return pose

    def perceive(self, ctx, colour, neck=None, eyes=None):
        where = self.seen.pop(0) if len(self.seen) > 1 else self.seen[0]
        return SimpleNamespace(position_m=np.asarray(where, float), target_m=None,
                               neck_rad=None, eyes_rad=None)

    def grasp_plan(self, where):
        return None, np.zeros(3), np.zeros(3), None

    def reach(self, ctx, q):
        pass

    def close_lift_hold(self, ctx, step):
        self.closed += 1

    def feels_held(self, world):
        return True

    def withdraw(self, ctx, up_m, open_s=0.3):
        self.withdrawn += 1


def _picker(bench, region=None, **params):
    """A picker on the fake bench: every object within reach, no truth, and no keep-out but
    8.5 cm all round."""
    params = ImitateTaskParams(**params)
    servo = SimpleNamespace(run=lambda ctx, k, seen, pre: {"touched": True, "touch_step": 1})
    memory = SimpleNamespace(commit=lambda: None, discard=lambda: None)
    reach = SimpleNamespace(reachable=lambda where: True, region=region)
    keep_out = KeepOut(params, ())
    keep_out.rule_sets = [PlanRules(min_distance_m=0.085)]
    scorer = SimpleNamespace(measure_touch=lambda world, name, scene: {},
                             measure_object=lambda world, name, scene: {})
    return Picker(params, bench, servo, memory, reach, keep_out, scorer)


def _pick(objects_seen, palm_at_touch, others=None):
    world = _World()
    bench = _Bench(world, objects_seen, np.asarray(palm_at_touch, float))
    picker = _picker(bench, pick_retries=1, early_touch_m=0.03)
    out = {}
    fresh, offset = picker.pick(SimpleNamespace(world=world), {}, "obj", "red",
                                SimpleNamespace(neck_rad=None, eyes_rad=None), out, others or {})
    return bench, out, fresh


def test_a_touch_with_the_palm_at_the_object_closes_the_hand():
    obj = [0.30, -0.15, 0.655]
    bench, out, fresh = _pick([obj], np.add(obj, [0.005, 0.0, 0.01 + 0.004]))
    assert bench.closed == 1 and fresh is not None
    assert out["attempts"][0]["short_m"] < 0.01 and not out["attempts"][0].get("early")


def test_an_early_touch_backs_out_without_closing_and_gives_up_when_nothing_moved():
    """The palm 5 cm short of the object when the touch came, a neighbour nearer the palm than
    the object: the hand does not close on it, backs out, looks again: the object is where it
    was, so it stops (the step's repair moves the neighbour) instead of running into it again.
    With no neighbour by the hand it tries again (the edge of the object itself was touched)."""
    obj = [0.30, -0.15, 0.655]
    palm = np.add(obj, [-0.04, -0.03, 0.04])
    neighbour = [0.27, -0.20, 0.655]  # 2.2 cm from the palm, the object 5 cm
    bench, out, fresh = _pick([obj, obj], palm, others={"nb": neighbour})
    assert bench.closed == 0 and bench.withdrawn == 1 and fresh is None
    assert out["touched"] and out.get("blocked") and len(out["attempts"]) == 1
    assert out["attempts"][0]["early"] and out["attempts"][0]["short_m"] > 0.03
    far = [0.30, -0.30, 0.655]
    bench, out, fresh = _pick([obj, obj], palm, others={"far": far})
    assert bench.closed == 0 and bench.withdrawn == 2 and not out.get("blocked")
    assert len(out["attempts"]) == 2 and all(a["early"] for a in out["attempts"])
    assert "blocked_by" not in out  # nothing stands in the object's keep-out


def test_early_touches_with_a_neighbour_in_the_keep_out_name_it():
    """Two early touches, a neighbour 6 cm from the object (inside its keep-out) but farther
    from the palm than the object: the pick names it as what is in the way, so the step moves
    it aside before trying again."""
    obj = [0.30, -0.15, 0.655]
    palm = np.add(obj, [-0.04, 0.0, 0.04])
    bench, out, fresh = _pick([obj, obj], palm, others={"nb": [0.26, -0.105, 0.655],
                                                        "far": [0.30, -0.35, 0.655]})
    assert fresh is None and bench.closed == 0 and not out.get("blocked")
    assert [a["in_way"] for a in out["attempts"]] == [["nb"], ["nb"]]
    assert out["blocked_by"] == "nb"


def test_a_reach_that_ends_at_the_object_untouched_closes_the_hand():
    """The servo's approach ran out with the palm 1 cm over the object and no touch felt (a
    ball between the open jaws): the hand closes there (close_at_reach), not without it."""
    obj = [0.30, -0.15, 0.655]
    for close, closed in ((True, 1), (False, 0)):
        world = _World()
        bench = _Bench(world, [obj], np.add(obj, [0.005, 0.0, 0.01 + 0.004]))
        picker = _picker(bench, pick_retries=0, close_at_reach=close)
        picker.servo = SimpleNamespace(run=lambda ctx, k, seen, pre: {
            "touched": False, "touch_step": -1, "aligned": True})
        out = {}
        fresh, _ = picker.pick(SimpleNamespace(world=world), {}, "obj", "red",
                               SimpleNamespace(neck_rad=None, eyes_rad=None), out)
        assert bench.closed == closed and (fresh is not None) == close
        assert out["attempts"][0].get("closed_untouched", False) is close


def test_an_early_touch_that_pushed_the_object_is_tried_again_from_a_fresh_look():
    """The jaw's edge pushed the object itself 4 cm: it lies elsewhere now, so the robot
    servoes to it again (and this time the palm arrives)."""
    obj, pushed = [0.30, -0.15, 0.655], [0.30, -0.11, 0.655]
    world = _World()
    bench = _Bench(world, [obj, pushed], np.add(obj, [-0.04, -0.03, 0.04]))
    picker = _picker(bench, pick_retries=1, early_touch_m=0.03)
    runs = []

    def servo(ctx, k, seen, pre):
        runs.append(seen.position_m.copy())
        bench.palm = (np.add(obj, [-0.04, -0.03, 0.04]) if len(runs) == 1
                      else np.add(pushed, [0.0, 0.0, 0.01]))
        return {"touched": True, "touch_step": 1}

    picker.servo = SimpleNamespace(run=servo)
    out = {}
    fresh, _ = picker.pick(SimpleNamespace(world=world), {}, "obj", "red",
                           SimpleNamespace(neck_rad=None, eyes_rad=None), out)
    assert len(runs) == 2 and np.allclose(runs[1], pushed)
    assert fresh is not None and bench.closed == 1 and not out.get("blocked")


def test_making_room_moves_the_blocker_to_the_nearest_clear_cell():
    """The neighbour in the way goes to the nearest cell clear of every other object by the
    roomiest keep-out (here 8.5 cm all round), not anywhere: a small move out of the way."""
    region = Region((0.26, 0.34), (-0.30, 0.0))
    picker = _picker(_Bench(_World(), [[0.0, 0.0, 0.0]], np.zeros(3)), region=region)
    seen = {"stuck": [0.30, -0.15, 0.655], "nb": [0.30, -0.10, 0.655],
            "other": [0.30, -0.28, 0.655]}
    looked = {n: SimpleNamespace(position_m=np.array(v), target_m=None) for n, v in seen.items()}
    moves = []
    picker.pick_and_place = lambda ctx, scene, name, colour, where, goal, others, made_room_for: \
        moves.append((name, np.asarray(goal), made_room_for)) or {"feels_held": True}
    scene = {n: n + "_body" for n in seen}
    room = picker.make_room(None, scene, {n: n for n in seen}, looked, "stuck", "nb")
    assert room == {"feels_held": True} and len(moves) == 1
    name, goal, made_for = moves[0]
    assert name == "nb_body" and made_for == "stuck"
    clear = [c for c in region.grid()
             if all(np.hypot(*(c - np.array(seen[o][:2]))) >= 0.085 for o in ("stuck", "other"))]
    nearest = min(clear, key=lambda c: np.hypot(*(c - np.array(seen["nb"][:2]))))
    assert np.allclose(goal, nearest)
    assert np.hypot(*(goal - np.array(seen["stuck"][:2]))) >= 0.085


# ---- the robot's own check of a step -------------------------------------------------------------
def test_a_repair_leaves_the_failed_picks_in_place_and_an_absolute_step_moves_its_mover_only():
    """The objects the hand touched but could not pick stay where they are in the next plan
    (the others are moved to make room); an absolute step moves its mover and nothing else
    (the step is that object's move), whatever failed."""
    from devstages.stages.imitate_task.stage import StepLedger

    names = ["A", "B", "C"]
    ledger = StepLedger(failed={"A", "B"})
    assert ledger.keep({"step": "relational"}, ["A"], names) == ("A", "B")
    assert ledger.keep({"step": "relational"}, ["A"], names, repair=False) == ()
    assert ledger.keep({"step": "absolute"}, ["A"], names) == ("B", "C")
    assert StepLedger().keep({"step": "absolute"}, ["A"], names) == ("B", "C")


def test_an_absolute_step_whose_object_did_not_move_is_seen_as_not_done():
    """The relations held before and after an absolute step; only the moved object's place says
    whether the step was made: the robot's own check looks at it (and so corrects a failed
    pick), a relational step's check needs the relations only."""
    from devstages.stages.imitate_task.planning import StepPlanner

    planner = StepPlanner(ImitateTaskParams(absolute_check_m=0.02), Region(), keep_out=None)
    required = {("lateral", "A", "B"): "+"}
    start = {"A": np.array([0.30, -0.05]), "B": np.array([0.30, -0.20])}
    target = {"A": [0.27, -0.04]}
    absolute = {"step": "absolute", "moved": ["A"]}
    relational = {"step": "relational", "moved": ["A"]}
    check = planner.sees_done
    assert check(start, required, relational, target)
    assert not check(start, required, absolute, target)       # A still where it was
    assert not check(start, required, absolute, None)         # nothing planned
    moved = {**start, "A": np.array([0.275, -0.045])}
    assert check(moved, required, absolute, target)            # seen within 2 cm of plan
    swapped = {**moved, "B": np.array([0.30, 0.0])}
    assert not check(swapped, required, absolute, target)      # relations broken
    # seen within 2 cm of the plan, but the hand never felt it held: a planned move of 2-3 cm
    # is within the eyes' error, so the robot trusts its touch and tries again
    assert check(moved, required, absolute, target, carried={"A"})
    assert not check(moved, required, absolute, target, carried=set())
    assert check(start, required, relational, target, carried=set())


def test_the_hand_backs_out_farther_when_the_palm_still_feels_the_object_after_opening():
    """An object deep between the open jaws (the palm still touching it) is hooked by the jaws'
    tips on the way up unless the hand first backs out farther along its axis (realistic seed
    30: 3 of 13 cylinders the palm touched after opening fell over in the retract)."""
    from devstages.control.place import PlaceParams, place_held

    def backed_out_m(palm_force_n):
        reached = []
        family = SimpleNamespace(
            hand_chain=SimpleNamespace(pose=lambda q: np.eye(4)),
            posture=lambda servo: np.asarray(servo, float), servo_of=lambda q: np.asarray(q),
            solve=lambda target, start: (np.asarray(target, float), 0.0),
            approach_axis=lambda servo: np.array([1.0, 0.0, 0.0]),
            hand_position=lambda servo: np.asarray(servo, float))
        bench = SimpleNamespace(family=family, reach=lambda ctx, q: reached.append(np.array(q)),
                                _step=lambda world, n: None)
        world = SimpleNamespace(read_joints=lambda group: np.zeros(3), dt_s=0.01,
                                command_joints=lambda group, q: None,
                                groups={"hand": SimpleNamespace(lower_rad=0.0)},
                                touch=lambda: {"palm": palm_force_n, "fingers": 0.0})
        place_held(SimpleNamespace(world=world), bench, [0.3, -0.1, 0.66], np.zeros(3),
                   PlaceParams(retract_m=0.03, deep_retract_m=0.04))
        down, back = reached[1], reached[2]
        return float(down[0] - back[0])

    assert backed_out_m(0.0) == pytest.approx(0.03)
    assert backed_out_m(2.5) == pytest.approx(0.07)


# ---- where the robot may put and pick objects ----------------------------------------------------
def test_the_region_is_not_cut_to_the_babbled_palm_coverage_unless_asked():
    """The robot's estimate of an object is the babbling-corrected stereo point and its own
    arm model solves the posture: a place outside the babbled palm coverage (margin -5 cm) is
    on its side of the table; with palm_coverage_cut it is not. Fallen off, or pushed well
    past the region, an object is out of reach either way."""
    from devstages.stages.imitate_task.region import ReachableRegion

    class _Region(ReachableRegion):
        def _posture_nodes(self, region):
            return {}  # (no own arm model here: no placement cells)

        def _palm_margin(self, xy):
            return -0.05

    def region(cut):
        return _Region(ImitateTaskParams(palm_coverage_cut=cut), SimpleNamespace(map=object()),
                       table_z_m=0.63)

    outside_coverage = np.array([0.30, -0.12, 0.655])
    assert region(False)._covered(outside_coverage[:2])
    assert region(False).reachable(outside_coverage)
    assert not region(True)._covered(outside_coverage[:2])
    assert not region(True).reachable(outside_coverage)
    assert region(False).reachable(np.array([0.36, -0.01, 0.655]))      # just past the edge
    assert not region(False).reachable(np.array([0.30, -0.12, 0.30]))   # fallen off the table
    assert not region(False).reachable(np.array([0.45, -0.12, 0.655]))  # pushed far away


def test_the_pick_diagnosis_records_how_the_object_is_turned():
    """A cube's faces against the jaws: the truth diagnosis of a pick logs the object's yaw
    (and its lean), so picks can be told apart by how the cube stood to the hand."""
    from devstages.stages.imitate_task.scoring import TaskScorer

    yaw, lean = 0.5, 0.2
    turn = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    tip = np.array([[1, 0, 0], [0, np.cos(lean), -np.sin(lean)], [0, np.sin(lean), np.cos(lean)]])
    pose = np.eye(4)
    pose[:3, :3] = turn @ tip
    pose[:3, 3] = [0.3, -0.1, 0.66]
    truth = SimpleNamespace(object_pose=lambda name: pose, touching=lambda name: {},
                            object_position=lambda name: pose[:3, 3])
    seen = TaskScorer(ImitateTaskParams()).measure_object(SimpleNamespace(truth=truth),
                                                          "green_block", scene={})
    assert seen["yaw_rad"] == pytest.approx(yaw)
    assert seen["tilt_rad"] == pytest.approx(lean)
