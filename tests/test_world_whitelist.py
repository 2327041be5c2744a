"""The robot touches the world only through its robot-facing calls: a whitelist, not a blacklist.

tests/test_truth_access.py guards `world.truth`; this test guards everything else a stage could
reach through the world object (the demonstrator's true hand, the simulator's client, the true
chains, the link poses). Every use of the world outside devstages/sim is classified:

- ROBOT_FACING: what the robot has (eye images, joint readings and commands, touch, its own
  model: chains, eye poses, intrinsics, joint groups, home posture; the clock). Allowed anywhere.
- EXPERIMENTER: what the experimenter does to set up and run a trial (placing and hiding
  objects, seating and starting the demonstrator, resetting the world, logging). Allowed in
  stages and the framework, never in the robot-side layers (control, perception, learning,
  imitation), which see the world only through ROBOT_FACING.
- TRUTH: what only the simulator knows (the true joint state and link poses included). Allowed
  only in metric and trial set-up functions (the prefixes of test_truth_access.py) and in the
  framework's logging (core, record), which writes the true state to the log.

A name in none of the lists is flagged: a new world call is classified here on purpose, with a
reason, before any code may use it.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

from tests.test_truth_access import ALLOWED_PREFIXES, package_sources

EXEMPT_FOLDERS = ("sim",)
LOGGING_FOLDERS = ("core", "record")  # they log the true state (/robot/joint_state, /robot/tf)
ROBOT_SIDE_FOLDERS = ("control", "perception", "learning", "imitation")
ROBOT_SIDE_MODULES = ("grasping/servo.py",)

ROBOT_FACING = frozenset({
    "render_eyes", "eyes",                                   # the eye cameras
    "read_joints", "read_joint_velocities", "touch",         # proprioception and skin
    "command_joints", "commanded_joints",                    # motor commands (and their echo)
    "chain", "chain_q", "eye_poses", "camera_intrinsics",    # the robot's own (erred) model
    "groups", "home", "robot",                               # its joint groups, home, robot.yaml
    "dt_s", "time_s", "time_ns", "step", "steps_done",       # the clock
})
EXPERIMENTER = frozenset({
    "experimenter",                                          # places, hides, names the objects
    "demonstrator.play", "demonstrator.reset", "demonstrator.stop", "demonstrator.enter",
    "demonstrator.leave", "demonstrator.reach_for", "demonstrator.wait_for_robot",
    "demonstrator.random_script", "demonstrator.present", "demonstrator.busy",
    "demonstrator.waiting_for_robot",                        # seats, starts and waits for it
    "demonstrator.can_reach",                                # lays out targets both can reach
    "demonstrator.seat",                                     # seats it, turned, for a trial
    "demonstrator",                                          # `if world.demonstrator is None`
    "set_joints", "reset", "continue_clock", "close", "open",  # trial set-up, run bookkeeping
    "scene", "table",                                        # the configured scene
    "on_state", "render_overview",                           # logging and the overview camera
    "stereo_pairs_rendered", "physics_steps_simulated",      # the bench's cost counters
})
TRUTH = frozenset({
    "truth", "link_poses", "joint_state",                    # joint_state: true, for the log
    "demonstrator.hand_position", "demonstrator.holding",
    "demonstrator.timeline", "demonstrator.link_poses",
    "demonstrator.shoulder_m", "demonstrator.rest_hand_m",   # where it sits: trial set-up only
})
WORLD_NAMES = ("world", "_world")  # a name, or an attribute (ctx.world, self._world)
TWO_LEVEL = ("demonstrator",)      # members classified by their own member


def _root_prefix(node: ast.AST, aliases: dict[str, str]) -> str | None:
    """'' for the world itself, 'demonstrator.' for the world's demonstrator, None otherwise."""
    if isinstance(node, ast.Name):
        return "" if node.id in WORLD_NAMES else aliases.get(node.id)
    if isinstance(node, ast.Attribute):
        if node.attr in WORLD_NAMES:
            return ""
        if node.attr in TWO_LEVEL and _root_prefix(node.value, aliases) == "":
            return f"{node.attr}."
    return None


class _Checker(ast.NodeVisitor):
    def __init__(self, where: str, robot_side: bool, logs_truth: bool = False) -> None:
        self.where, self.robot_side, self.logs_truth = where, robot_side, logs_truth
        self.functions: list[str] = []
        self.aliases: list[dict[str, str]] = [{}]  # per scope: name -> prefix it stands for
        self.found: list[str] = []

    @property
    def allowed_truth(self) -> bool:
        return any(name.startswith(ALLOWED_PREFIXES) for name in self.functions)

    def _flag(self, node: ast.AST, what: str) -> None:
        func = self.functions[-1] if self.functions else "<module>"
        self.found.append(f"{self.where}:{node.lineno} in {func}(): {what}")

    def _visit_function(self, node) -> None:
        self.functions.append(node.name)
        self.aliases.append({})
        self.generic_visit(node)
        self.aliases.pop()
        self.functions.pop()

    visit_FunctionDef = visit_AsyncFunctionDef = _visit_function

    def _prefix(self, node: ast.AST) -> str | None:
        merged: dict[str, str] = {}
        for scope in self.aliases:
            merged.update(scope)
        return _root_prefix(node, merged)

    def _judge(self, node: ast.AST, member: str) -> None:
        shown = f"world.{member}"
        if member in ROBOT_FACING or member.split(".")[0] in ROBOT_FACING:
            return
        if member in EXPERIMENTER or member.split(".")[0] in EXPERIMENTER - {"demonstrator"}:
            if self.robot_side:
                self._flag(node, f"{shown} is the experimenter's, not the robot's: robot-side "
                           "code sees the world only through its robot-facing calls")
            return
        if member in TRUTH or member.split(".")[0] in TRUTH:
            if not (self.allowed_truth or self.logs_truth) or self.robot_side:
                self._flag(node, f"{shown} is ground truth: read it only in a metric or trial "
                           "set-up function")
            return
        self._flag(node, f"{shown} is in no list of tests/test_world_whitelist.py (robot-facing, "
                   "experimenter, truth): classify it there first")

    def visit_Attribute(self, node: ast.Attribute) -> None:
        prefix = self._prefix(node.value)
        if prefix is not None:
            parent = getattr(node, "_parent", None)
            two_level = prefix == "" and node.attr in TWO_LEVEL
            if not (two_level and isinstance(parent, ast.Attribute) and parent.value is node):
                self._judge(node, prefix + node.attr)  # world.demonstrator.x is judged at .x
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        if (isinstance(node.func, ast.Name) and node.func.id == "getattr" and len(node.args) >= 2
                and isinstance(node.args[1], ast.Constant)):
            prefix = self._prefix(node.args[0])
            if prefix is not None:
                self._judge(node, prefix + str(node.args[1].value))
        self.generic_visit(node)

    def visit_Assign(self, node: ast.Assign) -> None:
        self.visit(node.value)
        pairs = []
        for target in node.targets:
            if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple):
                pairs += list(zip(target.elts, node.value.elts))
            else:
                pairs.append((target, node.value))
        for target, value in pairs:
            if not isinstance(target, ast.Name):
                continue
            prefix = self._prefix(value)
            if prefix is not None:
                self.aliases[-1][target.id] = prefix
        for target in node.targets:
            self.visit(target)


def _with_parents(tree: ast.AST) -> ast.AST:
    for parent in ast.walk(tree):
        for child in ast.iter_child_nodes(parent):
            child._parent = parent
    return tree


def world_violations(source: str, where: str = "<source>", robot_side: bool = False,
                     logs_truth: bool = False) -> list[str]:
    checker = _Checker(where, robot_side, logs_truth)
    checker.visit(_with_parents(ast.parse(source, filename=where)))
    return checker.found


def _robot_side(rel: Path) -> bool:
    return rel.parts[0] in ROBOT_SIDE_FOLDERS or rel.as_posix() in ROBOT_SIDE_MODULES


def package_violations() -> list[str]:
    return [found for rel, where, source in package_sources(EXEMPT_FOLDERS)
            for found in world_violations(source, where, robot_side=_robot_side(rel),
                                          logs_truth=rel.parts[0] in LOGGING_FOLDERS)]


def test_the_package_uses_the_world_only_through_its_classified_calls():
    found = package_violations()
    assert not found, "\n".join(found)


def test_the_lists_do_not_overlap():
    assert not ROBOT_FACING & EXPERIMENTER and not ROBOT_FACING & TRUTH \
        and not EXPERIMENTER & TRUTH


def _check(code: str, robot_side: bool = False) -> list[str]:
    return world_violations(textwrap.dedent(code), robot_side=robot_side)


def test_robot_facing_calls_pass_everywhere():
    code = """
        def control(ctx, world):
            images = world.render_eyes()
            q = ctx.world.read_joints("arm")
            world.command_joints("arm", q)
            chain = self.world.chain("hand")
            world.step(4)
            return world.touch(), world.camera_intrinsics("left"), world.time_s
        """
    assert _check(code) == [] and _check(code, robot_side=True) == []


def test_what_slipped_past_a_truth_only_check_is_flagged():
    found = _check("""
        def decide(ctx, world):
            hand = world.demonstrator.hand_position()      # 3 the demonstrator's true hand
            client = world._client                         # 4 the simulator itself
            poses = ctx.world.link_poses()                 # 5 every link's true pose
            chain = world._true_chain("hand")              # 6 the true chain
            w = ctx.world
            who = w.demonstrator.holding                   # 8 through an alias
            other = getattr(world, "_objects")             # 9 through getattr
            d = world.demonstrator
            where = d.hand_position()                      # 11 through the demonstrator alias
            return hand, client, poses, chain, who, other, where
        """)
    lines = sorted(int(f.split(":")[1].split()[0]) for f in found)
    assert lines == [3, 4, 5, 6, 8, 9, 11], found
    assert sum("ground truth" in f for f in found) == 4
    assert sum("in no list" in f for f in found) == 3


def test_truth_is_allowed_in_metric_and_set_up_functions_only():
    code = """
        def _measure_hand(world):
            return world.demonstrator.hand_position(), world.link_poses()
        """
    assert _check(code) == []
    assert len(_check(code.replace("_measure_hand", "plan_reach"))) == 2


def test_robot_side_code_may_not_play_the_experimenter():
    code = """
        def servo(world):
            world.experimenter.place("ball", (0.3, 0.0, 0.0))
            world.set_joints("arm", q)
            if not world.demonstrator.busy:
                return world.read_joints("arm")
        """
    assert _check(code) == []
    found = _check(code, robot_side=True)
    assert len(found) == 3 and all("experimenter's, not the robot's" in f for f in found)
