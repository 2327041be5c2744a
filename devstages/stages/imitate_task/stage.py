"""Stage `imitate_task`: imitation of tasks (D5.2 section 4.3): "the task is repeated by the robot,
using the task description and all the modules previously learned"; "the imitation task will proceed
in order to have the same spatial relations. In case the demonstrator has made a movement and there
is no difference in the ordering of objects [...], the robot will mimic the absolute spatial
positions".

Input: the `task_description` product (what the robot understood while watching, not the
script). Each task, one demonstration (each once) on a fresh random layout of its objects on
the robot's side of the table, laid out by the experimenter so that the demonstration's true
first state holds (`layout.py`):
1. turn-taking: the robot looks at the demonstrator and waits until its eyes see the partner's
   hand back at rest (`turns`);
2. it maps its own objects with its eyes (foveation by colour; the arm-head map turns each
   foveated point into a position in its own arm frame, the learned calibration of D5.2
   section 4.1);
   the description's objects correspond to its own by colour and shape (`placement.correspondence`);
3. for each key point after the first: the relations to reproduce (`viewpoint`'s, judged from
   the robot's own side), the moved objects and a preferred place (the demonstrated displacement
   in its own frame); `placement.plan_step` finds where they go, clear of the hand's keep-out
   in the frame of each object's approach (`Clearance`: the open jaws and palm beside it, the
   wrist's way in behind it; without that trail where no plan keeps it);
4. pick (arm-head map to the vicinity, Broyden visual servoing with the `image_jacobian` memory,
   reflex grasp: contact and friction) and place (`control.place`: carry high, lower, open,
   retract);
5. it re-maps its objects and checks the key point's relations itself; a failed check is
   corrected (`corrections` times) by planning again from what it sees, leaving where they are
   the objects whose grasp the jaws felt close on nothing (something was in the way: a repair
   moves the others).

Scored against the demonstration's truth (in `TaskScorer` only, README "How it is scored"): an
absolute step when the demonstrated object truly moved by the demonstrated displacement (robot's
frame) and nothing else moved, a relational one when the relations the demonstrator truly
produced hold among the true positions; a task when every true step is reproduced.

Logged: `/<label>/plan` (each step's wanted relations, movers, targets), `/<label>/pick` (each
pick and place with the truth diagnosis of every phase: the object's pose and contacts, the
neighbours' positions), `/<label>/step` (outcome), `/<label>/task`, `/<label>/turn`,
`/<label>/servo`, `/<label>/eyes/*`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.control.broyden import JacobianMemory
from devstages.control.gaze_loop import EYES, NECK
from devstages.core.stage import Stage
from devstages.imitation.placement import KINDS, correspondence, stated
from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.keepout import KeepOut
from devstages.stages.imitate_task.layout import setup_trial, setup_trial_layout
from devstages.stages.imitate_task.pick import DeferredMemory, Picker, believed_position
from devstages.stages.imitate_task.planning import StepPlanner
from devstages.stages.imitate_task.region import ReachableRegion
from devstages.stages.imitate_task.scoring import TaskScorer
from devstages.stages.imitate_task.topics import TOPICS, loggable_positions, loggable_task
from devstages.stages.imitate_task.turns import TurnWatcher
from devstages.grasping.servo import VisualServo
from devstages.grasping.bench import GraspBench


@dataclass
class StepLedger:
    """What the hand did to the objects during one key point's step (its repairs depend on it)."""

    failed: set[str] = field(default_factory=set)  # touched but not held
    carried: set[str] = field(default_factory=set)  # felt held and put down
    roomed: set[str] = field(default_factory=set)  # a neighbour was moved away from

    def keep(self, point: dict, movers: list[str], names, repair: bool = True
             ) -> tuple[str, ...]:
        """The objects a plan leaves where they are: an absolute step moves only the
        demonstrated object (any other moved changes the positions it is to mimic); with
        `repair`, also those the hand failed to pick (something is in the way there)."""
        if point["step"] == "absolute":
            return tuple(sorted(set(names) - set(movers)))
        return tuple(sorted(self.failed)) if repair else ()


class ImitateTaskStage(Stage):
    name = "imitate_task"
    topics = TOPICS
    Params = ImitateTaskParams
    requires = ("arm_head_map", "task_description")
    provides = ()
    robot_needs = {"groups": ("head", "eyes", "arm", "hand"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand", "hand_marker"),
                   "touch": ("palm", "fingers", "thumb")}
    default_gate = {"task_success_rate": {"min": 0.8}, "turn_overlap_s": {"max": 0.0}}
    summary = "reproduce a described task with the robot's own objects: plan, pick, place, check"
    retry_keeps_learning = True  # the image_jacobian memory carries over

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return ("task_success_rate", "step_success_rate", "absolute_step_error_cm",
                "relational_step_success_rate", "absolute_step_success_rate",
                "end_to_end_relation_accuracy", "steps_not_attempted",
                "own_description_agreement", "exact_step_success_rate",
                "initial_point_rate", "self_check_agreement", "depth_relation_rate",
                "absolute_shift_cm", "pick_success_rate", "place_stay_rate", "corrections_used",
                "unplanned_steps", "turn_overlap_s", "response_latency_s", "turns_seen_rate",
                "tasks", "steps", "picks", "images_rendered")

    @classmethod
    def metric_help(cls):
        return {
            "task_success_rate": "tasks whose every true step of the demonstration the robot "
                                 "reproduced (truth: an absolute step's demonstrated "
                                 "displacement, a relational step's true relations)",
            "step_success_rate": "true steps of the demonstrations reproduced",
            "absolute_step_error_cm": "absolute steps: the demonstrated object's true "
                                      "displacement on the robot's side against the true "
                                      "demonstrated displacement in the robot's frame (median)",
            "relational_step_success_rate": "relational true steps after which the relations "
                                            "the demonstrator truly produced hold (truth)",
            "absolute_step_success_rate": "absolute true steps reproduced (displacement within "
                                          "absolute_tolerance_m, no other object moved)",
            "end_to_end_relation_accuracy": "relations of each demonstration's true final state "
                                            "that hold on the robot's side at the task's end",
            "steps_not_attempted": "true steps the robot made no move for (no key point of its "
                                   "description in the step's two states, or no plan)",
            "own_description_agreement": "robot steps after which the relations of its own "
                                         "description hold (truth positions): what it meant "
                                         "to do, not what was asked",
            "exact_step_success_rate": "robot steps after which also no unstated relation of "
                                       "its description holds (side by side stays so)",
            "initial_point_rate": "tasks whose set-up layout holds the true first state",
            "self_check_agreement": "steps where the robot's own visual check agreed with the truth",
            "depth_relation_rate": "in front of / behind relations (not required unless in "
                                   "relation_kinds) that hold after the steps",
            "absolute_shift_cm": "how far an absolute step's plan had to move from the "
                                 "described displacement (region, relations, clearance)",
            "pick_success_rate": "picks after which the object was held off the table (truth)",
            "place_stay_rate": "placed objects at rest on the table a moment later (truth)",
            "turn_overlap_s": "time the robot's arm moved while the demonstrator's hand moved",
            "response_latency_s": "median time from the partner's hand truly at rest to the "
                                  "robot's first movement",
            "turns_seen_rate": "tasks where the robot saw the partner's turn end (not timeout)",
        }

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = []
        for kind in params.relation_kinds:
            if kind not in KINDS:
                problems.append(("relation_kinds", f"'{kind}' is not one of {', '.join(KINDS)}"))
        for key in ("region_x_m", "region_y_m"):
            v = getattr(params, key)
            if len(v) != 2 or v[0] >= v[1]:
                problems.append((key, f"expected (min, max), got {list(v)}"))
        slack = params.keep_out_slack_m
        if len(slack) != 2 or min(slack) < 0.0 or slack[0] > slack[1]:
            problems.append(("keep_out_slack_m", f"expected (prior, most), 0 <= prior <= most, "
                                                 f"got {list(slack)}"))
        if params.turn_taking and scene.demonstrator is None:
            problems.append(("turn_taking", "the scene has no demonstrator: add `demonstrator: "
                             "{}` under scene or set turn_taking: false"))
        if "arm" in robot.groups and len(params.arm_rest_rad) != len(robot.groups["arm"].joints):
            problems.append(("arm_rest_rad", f"expected {len(robot.groups['arm'].joints)} values"))
        return problems

    def __init__(self, params, ctx) -> None:
        super().__init__(params, ctx)
        self.bench: GraspBench | None = None  # the rest is made with it, on the first run

    # ---- set-up -------------------------------------------------------------------------------
    def _prepare(self, ctx) -> None:
        """The parts, each given what it works with: the bench (eyes, arm, hand), the servo and
        its memory, the reachable region, the keep-out, the planner, the picker, the truth."""
        p = self.params
        self.bench = GraspBench(p, ctx)
        self.memory = DeferredMemory(_jacobian_memory(p, self.bench, ctx))
        self.servo = VisualServo(p, self.bench, self.memory)
        self.reach = ReachableRegion(p, self.bench,
                                     ctx.world.experimenter.table_top_z_m() or 0.0)
        self.region = self.reach.region
        self.keep_out = KeepOut(p, self.reach.yaw_nodes)
        self.planner = StepPlanner(p, self.region, self.keep_out)
        self.scorer = TaskScorer(p)
        self.picker = Picker(p, self.bench, self.servo, self.memory, self.reach, self.keep_out,
                             self.scorer)
        # (objects, not pairs: Foxglove's JSON-schema parser cannot describe a list of lists)
        ctx.log("region", {"cells": [{"x_m": float(x), "y_m": float(y)}
                                     for x, y in self.region.cells],
                           "x_m": list(self.region.x_m), "y_m": list(self.region.y_m),
                           "approach_yaw_nodes": [{"x_m": float(x), "y_m": float(y),
                                                   "yaw_rad": float(yaw)}
                                                  for x, y, yaw in self.reach.yaw_nodes]})
        self.watcher = TurnWatcher(ctx.world, p.watch_period_s, p.look_at_m) \
            if p.turn_taking else None

    def _own_objects(self, ctx, demo: dict) -> list[dict]:
        """The robot's own objects: its near-space map's (colour, shape), else the colours the
        description names (it looks for those)."""
        nsm = ctx.products.get("near_space_map") if self.params.use_near_space_map else None
        if nsm is not None and len(nsm):
            own = [{"colour": o.colour, "shape": o.shape} for o in nsm]
            if {d["colour"] for d in demo["objects"]} <= {o["colour"] for o in own}:
                return own
        return [{"colour": d["colour"], "shape": d["shape"]} for d in demo["objects"]]

    def _setup_trial(self, ctx, td, i: int, colours: dict[str, str], rng) -> tuple[dict, list]:
        """The experimenter lays the demonstration's objects out on the robot's side so that
        the relations the demonstrator truly started from hold (its own rules, not the
        robot's: `setup_trial_layout`), hides the rest, robot at home, the demonstrator starts
        its end of turn. (the robot's scene: description name -> the object of its colour,
        the demonstration's objects first; the demonstration's object names)."""
        truth = td.truth[i]
        names = [o["name"] for o in truth["objects"]]
        layout = setup_trial_layout(rng, truth, self.params, self.region)
        scene = {}
        for n, colour in colours.items():
            pool = names + [o for o in ctx.world.experimenter.object_names() if o not in names]
            found = [o for o in pool if ctx.world.experimenter.object_spec(o).colour == colour
                     and not ctx.world.experimenter.object_spec(o).kinematic
                     and o not in scene.values()]
            if found:
                scene[n] = found[0]
        setup_trial(ctx.world, self.params, layout, rng)
        return scene, names

    # ---- perception ---------------------------------------------------------------------------
    def _look_home(self, ctx) -> None:
        home = ctx.world.home()
        self.bench.move_head(ctx.world, home[NECK], home[EYES])

    def _map(self, ctx, colours: dict[str, str]) -> dict:
        """Foveate each of the robot's objects: name -> Perceived (own arm frame) or missing."""
        self._look_home(ctx)
        seen = {}
        for n, colour in colours.items():
            s = self.bench.perceive(ctx, colour)
            if s is not None:
                seen[n] = s
        return seen

    # ---- one task -------------------------------------------------------------------------------
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        if self.bench is None:
            self._prepare(ctx)
        self.bench.images = self.bench.physics_steps = 0
        if self.watcher is not None:
            self.watcher.images = 0
        td = ctx.products["task_description"]
        demos = self.scorer.scored_demonstrations(td)[:p.tasks]
        tasks = []
        for t, i in enumerate(demos):  # each demonstration once: distinct tasks
            tasks.append(self._task(ctx, t, td, i))
            ctx.progress(t + 1, len(demos), task_success_rate=float(
                np.mean([x["success"] for x in tasks])))
        from devstages.stages.imitate_task.plots import plot_tasks
        plot_tasks(ctx, tasks, self.region)
        images = self.bench.images + (self.watcher.images if self.watcher else 0)
        return self.scorer.metrics(tasks, images)

    def _task(self, ctx, t: int, td, i: int) -> dict:
        p, world = self.params, ctx.world
        demo = td.demonstrations[i]
        own = self._own_objects(ctx, demo)
        match = correspondence(demo["objects"], own)
        colours = {d["name"]: own[match[d["name"]]]["colour"] for d in demo["objects"]
                   if d["name"] in match}
        try:
            scene, names = self._setup_trial(ctx, td, i, colours, ctx.rng)
        except ValueError as problem:  # no layout of the robot's side holds the first state
            ctx.log("task", {"task": t, "laid_out": False, "problem": str(problem)})
            return self._score_unlaid(t, td, i)
        colours = {n: c for n, c in colours.items() if n in scene}
        turn = {"seen_end": False, "t_end_s": None}
        if self.watcher is not None:
            turn = self.watcher.watch(ctx, p.turn_timeout_s, p.turn_confirm_s)
        t_act = world.time_s
        seen = self._map(ctx, colours)
        out = {"task": t, "demonstration": i, "steps": [], "turn": turn, "t_act_s": t_act,
               "initial": self.scorer.score_initial(world, td, i, names)}
        for k in range(1, len(demo["task_points"])):
            step = self._step(ctx, t, k, demo, scene, colours, seen, names)
            seen = step.pop("seen")
            out["steps"].append(step)
        out["t_done_s"] = world.time_s
        out.update(self.scorer.measure_turn(world, t_act, out["t_done_s"]))
        out.update(self._score_task(world, td, i, out, names))
        ctx.log("task", loggable_task(out))
        return out

    def _score_task(self, world, td, i: int, out: dict, names: list) -> dict:
        """Against the demonstration: each true step, the final relations, the task."""
        final = self.scorer.measure_scene(world, names)
        score = self.scorer.score_demonstration(td, i, td.demonstrations[i]["task_points"],
                                                out["steps"], final)
        for rec in score["true_steps"]:  # the robot step that attempted it carries its outcome
            for step in out["steps"]:
                if step["index"] == rec.get("robot_step"):
                    step["ok"] = rec["ok"]
        score["success"] = bool(out["initial"]["ok"]
                                and all(r["ok"] for r in score["true_steps"]))
        return score

    def _score_unlaid(self, t: int, td, i: int) -> dict:
        """A task the experimenter could not lay out on the robot's side: failed, every step
        not attempted."""
        score = self.scorer.score_demonstration(td, i, [], [], None)
        return {"task": t, "demonstration": i, "steps": [], "turn": {"seen_end": False},
                "overlap_s": 0.0, "latency_s": None, "initial": {"ok": False},
                "success": False, "laid_out": False, **score}

    def _step(self, ctx, t, k, demo, scene, colours, seen, names) -> dict:
        p = self.params
        point = dict(demo["task_points"][k], step=self.planner.step_kind(demo, k))
        wanted = self.planner.wanted(demo, k)
        required = stated(wanted)
        kinds = tuple(p.relation_kinds)
        before_true = self.scorer.measure_scene(ctx.world, names)
        res = {"task": t, "index": k, "kind": point["step"], "moved": list(point["moved"]),
               "planned": False, "picks": [], "corrections": 0, "ok": None,
               "true_before_m": {n: v.tolist() for n, v in before_true.items()}}
        preferred = start_own = None
        ledger = StepLedger()
        for attempt in range(1 + p.corrections):
            own_xy = {n: believed_position(s)[:2].copy() for n, s in seen.items()}
            if len(own_xy) < len(colours):
                break  # an object not found: nothing to plan with
            if attempt > 0 and self.planner.sees_done(own_xy, required, point,
                                                      _goal(point, res, preferred),
                                                      ledger.carried):
                break  # the robot sees the key point holds (and an absolute move made)
            if preferred is None:
                preferred = self.planner.preferred(demo, k, own_xy)
                start_own = {n: v.copy() for n, v in own_xy.items()}
            movers = [m for m in point["moved"] if m in own_xy]
            plan = self.planner.plan(own_xy, wanted, required, preferred, movers, ctx.rng,
                                     ledger.keep(point, movers, own_xy),
                                     room=self.planner.next_absolute(demo, k))
            if plan is None and ledger.failed:  # nothing else to move: try those picks again
                plan = self.planner.plan(own_xy, wanted, required, preferred, movers, ctx.rng,
                                         ledger.keep(point, movers, own_xy, repair=False))
            ctx.log("plan", loggable_positions({
                             "task": t, "index": k, "attempt": attempt, "kind": point["step"],
                             "keep_out_slack_m": self.keep_out.slack_m(),
                             "movers": movers, "wanted": _loggable_slots(wanted, kinds),
                             "seen_m": {n: v.tolist() for n, v in own_xy.items()},
                             "preferred_m": {n: v.tolist() for n, v in preferred.items()},
                             "targets_m": {} if plan is None else
                             {n: np.asarray(v).tolist() for n, v in _moves(plan)},
                             "moves": [] if plan is None else
                             [{"object": n, "x_m": float(v[0]), "y_m": float(v[1])}
                              for n, v in _moves(plan)]}, "seen_m", "preferred_m", "targets_m"))
            if plan is None or attempt > 0 and point["step"] == "absolute" and all(
                    np.linalg.norm(np.subtract(xy, own_xy[n])) <= p.absolute_check_m
                    for n, xy in _moves(plan)):
                break  # (an absolute step: no place nearer the demonstrated one than here)
            res["planned"] = True
            res["corrections"] = attempt
            res["targets_own_m"] = {n: np.asarray(v).tolist() for n, v in _moves(plan)}
            seen = self._carry_out(ctx, plan, scene, colours, seen, res, ledger)
        own_xy = {n: believed_position(s)[:2] for n, s in seen.items()}
        res["self_check"] = len(own_xy) == len(colours) and self.planner.sees_done(
            own_xy, required, point, _goal(point, res, preferred), ledger.carried)
        res.update(self.scorer.score_step(ctx.world, scene, wanted, point, before_true,
                                          start_own, res.get("targets_own_m"), preferred))
        ctx.log("step", loggable_positions({key: v for key, v in res.items()
                                            if key not in ("picks", "ok")},
                                           "targets_own_m", "true_xy", "true_before_m",
                                           "true_after_m"))
        res["seen"] = seen
        return res

    def _carry_out(self, ctx, plan, scene, colours, seen, res, ledger: StepLedger) -> dict:
        """Each of the plan's moves in turn (a move that made room for a blocked pick ends the
        plan: the next is planned from a fresh look), then a new look at the objects: what the
        robot now sees of them; the picks go to res["picks"], the own misses to
        res["own_misses_m"]."""
        moved: set[str] = set()
        placed: dict[str, np.ndarray] = {}
        for name, xy in _moves(plan):
            where = seen[name]
            if name in moved:  # put aside a moment ago: find it there
                self._look_home(ctx)
                where = self.bench.perceive(ctx, colours[name]) or where
            others = {n: believed_position(v) for n, v in seen.items() if n != name}
            pick = self.picker.pick_and_place(ctx, scene, scene[name], colours[name], where, xy,
                                              others)
            moved.add(name)
            res["picks"].append(pick)
            if pick["feels_held"]:
                placed[name] = np.asarray(xy, float)
                ledger.carried.add(name)
            elif pick["touched"]:
                ledger.failed.add(name)  # the jaws closed on nothing: something is in the way
            if self._made_room(ctx, pick, name, scene, colours, res, ledger):
                break
        seen = self._map(ctx, colours)
        res.setdefault("own_misses_m", []).extend(
            self.keep_out.own_misses(placed, seen, believed_position))
        return seen

    def _made_room(self, ctx, pick, name, scene, colours, res, ledger: StepLedger) -> bool:
        """After a pick the hand's early touches said a neighbour blocked (once per object and
        step, with make_room): that neighbour moved aside. True when it was."""
        blocker = pick.get("blocked_by")
        if pick["feels_held"] or blocker not in colours or not self.params.make_room \
                or name in ledger.roomed:
            return False
        ledger.roomed.add(name)
        room = self.picker.make_room(ctx, scene, colours, self._map(ctx, colours), name, blocker)
        if room is None:
            return False
        res["picks"].append(room)
        ledger.failed.discard(name)  # its way in is clear now: plan it again
        return True


def _jacobian_memory(params, bench, ctx) -> JacobianMemory:
    """The servo's Jacobian memory, with what the `image_jacobian` product learned earlier."""
    memory = JacobianMemory(params.memory_radius, bench.family.servo_joints)
    earlier = ctx.products.get("image_jacobian")
    if earlier is not None and len(earlier) and \
            tuple(earlier.joint_names) == tuple(memory.joint_names):
        for key, jac in zip(earlier.keys, earlier.jacobians):
            memory.store(key, jac)
    return memory


def _goal(point: dict, res: dict, preferred: dict | None) -> dict | None:
    """Where the robot checks its moved objects: an absolute step's demonstrated displacement
    (its description's, in its frame), a relational step's planned places."""
    if point["step"] == "absolute":
        return {n: np.asarray(v).tolist() for n, v in (preferred or {}).items()} \
            if res.get("targets_own_m") else None
    return res.get("targets_own_m")


def _moves(plan) -> list[tuple[str, np.ndarray]]:
    """A plan as its moves in order: a dict (each object once) or plan_all's parked list."""
    return list(plan.items()) if isinstance(plan, dict) else list(plan)


def _loggable_slots(wanted: dict, kinds) -> list[dict]:
    return [{"slot": key[0], "objects": list(key[1:]), "answer": answer}
            for key, answer in sorted(wanted.items()) if key[0] in kinds]
