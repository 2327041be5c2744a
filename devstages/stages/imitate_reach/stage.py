"""Stage `imitate_reach`: predict the goal of a demonstrator's reach and reach for it too (D5.2
section 2.6, Figure 6 right), as a game of turns (D5.2 section 3).

Each round the experimenter lays out 3 candidate targets (distinct colours, 8 cm apart) on the table
between the robot and the demonstrator, where both can reach them, and the demonstrator reaches
for one: at its own speed, on a path that may bow sideways, and in some rounds heading first for
one target and then switching to another. The robot sees only its eye images (`game`): it
tracks the partner's hand and the targets in 3-D (every stereo point through the fixation
correction its babbling taught, `self_calibration`: the head model alone puts the targets 4-6 cm
off under pathway_realistic), predicts the goal with both predictors on the
same tracks (D5.2's nearest-target rule and a direction-of-motion posterior; `predictor`
chooses which one acts), and reaches for the predicted target with the multimodal VITE
controller, the palm to `hover_m` above it (the demonstrator's own pre-grasp height). With
`response: anticipate` (the default) it starts as soon as it has decided, before the
demonstration ends (D5.2's reactive game); with `turn` it waits until it sees the partner's
hand back at rest. The
demonstrator waits for the robot's arm to come back to rest before the next round.

Ground truth (the script's goal, true positions) is read only in `_setup_trial*` (the layout
and the script) and `_measure*` / `_score*` (metrics).

Logged (topics under /<label>/): `eyes/left|right` (images), `tracks` (every control step: each
track's 3-D position, velocity, seen/occluded, centroids), `goal` (both predictors' scores while
the partner's hand moves), `decision` (every change of a predictor's goal), `reach` (the VITE
target and model hand), `turn` (turn starts/ends of both players, as the robot saw them),
`round` (the layout, the script and the round's scores).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devstages.control.multimodal import CONTROLLERS, ReachingGains
from devstages.control.turn_taking import RESPONSES
from devstages.core.stage import Stage, param
from devstages.perception.goal_prediction import PREDICTORS
from devstages.stages.imitate_reach.game import PlayerConfig, RobotPlayer
from devstages.stages.imitate_reach import scoring as scoring
from devstages.stages.imitate_reach.plots import plot_goals
from devstages.stages.imitate_reach.topics import TOPICS, loggable_round


@dataclass(frozen=True)
class ImitateReachParams:
    rounds: int = param(20, min=1, max=10000,
                        help="rounds of the game: one randomized demonstration each")
    targets: tuple[str, ...] = param(("red_ball", "green_block", "blue_cylinder"),
                                     help="scene objects used as candidate targets (distinct "
                                          "colours); the others are put away")
    targets_per_round: tuple[int, ...] = param(
        (3, 3), max=10, help="(min, max) targets on the table (fewer when no layout of more "
                             "fits the region at min_separation_m: targets_per_round_min "
                             "reports it)")
    target_region_m: tuple[float, ...] = param(
        (0.31, 0.39, -0.21, 0.0), unit="m",
        help="(x_min, x_max, y_min, y_max) where targets are laid out: baltazar's right arm "
             "reaches the pre-grasp points here without its forearm meeting the table, and "
             "without its upper arm meeting its torso (past y 0.02 m it does: blocked_reaches); "
             "points the robot's arm model or the demonstrator cannot reach are redrawn")
    min_separation_m: float = param(0.08, min=0.0, unit="m", help="least distance between targets")
    predictor: str = param("lookahead", choices=PREDICTORS,
                           help="which goal predictor the robot acts on (both are measured)")
    threshold_m: float = param(0.15, min=0.0, unit="m",
                               help="D5.2 section 2.6: the robot decides when the hand is this "
                                    "close to the closest target")
    engage_m: float = param(0.05, min=0.0, unit="m",
                            help="the movement is 'well engaged' once the hand has moved this far")
    direction_concentration: float = param(8.0, min=0.0,
                                           help="direction predictor: von Mises kappa")
    direction_memory_s: float = param(0.3, min=0.0, unit="s",
                                      help="direction predictor: evidence decay time")
    decide_probability: float = param(0.9, min=0.5, max=1.0,
                                      help="direction predictor: posterior needed to decide")
    lookahead_s: float = param(0.3, min=0.0, unit="s",
                               help="lookahead predictor: the hand's position is extrapolated "
                                    "this far along its velocity before the nearest target "
                                    "within lookahead_threshold_m is taken")
    lookahead_threshold_m: float = param(0.1, min=0.0, unit="m",
                                         help="lookahead predictor: the extrapolated hand this "
                                              "close (horizontally) to a target decides it")
    lookahead_margin_m: float = param(0.03, min=0.0, unit="m",
                                      help="lookahead predictor: ... when it is this much "
                                           "nearer that target than the next one")
    over_m: float = param(0.05, min=0.0, unit="m",
                          help="lookahead predictor: a hand slowing down horizontally this close "
                               "to a target is over it (a changed mind wins that target)")
    response: str = param("anticipate", choices=RESPONSES,
                          help="turn: act once the partner's hand is back at rest (the game of "
                               "turns); anticipate: act on the decision, before the "
                               "demonstration ends (D5.2 section 2.6)")
    switch_fraction: float = param(0.3, min=0.0, max=1.0,
                                   help="fraction of rounds whose demonstrator switches goal")
    switch_at_range: tuple[float, ...] = param(
        (0.3, 0.5), help="when the switch starts, as a fraction of the first movement's time")
    speed_range_m_s: tuple[float, ...] = param((0.3, 0.6), unit="m/s",
                                               help="demonstrator's peak hand speed (min, max)")
    lateral_curvature_range: tuple[float, ...] = param(
        (-0.15, 0.15), help="sideways bow of the hand path, fraction of its length (min, max)")
    hover_m: float = param(0.08, min=0.0, max=0.3, unit="m",
                           help="the palm's goal above the target's centre (pre-grasp)")
    success_tolerance_m: float = param(0.03, min=0.0, unit="m",
                                       help="a reach succeeds when the palm ends this close to "
                                            "the demonstrated target's pre-grasp point")
    controller: str = param("adaptive", choices=CONTROLLERS, help="multimodal VITE variant")
    cartesian_influence: float = param(3.0, min=0.0, help="kappa (adaptive: its maximum A)")
    vite_alpha: float = param(0.32, min=1e-4, max=1.0, help="VITE alpha per control step")
    vite_beta: float = param(0.08, min=1e-4, max=1.0,
                             help="VITE beta per control step (alpha = 4 beta: critical damping)")
    control_period_s: float = param(0.05, min=0.005, max=0.2, unit="s",
                                    help="time between two eye images / commands")
    rest_hand_m: tuple[float, ...] = param((0.20, -0.22, 0.85), unit="m",
                                           help="where the robot keeps its hand between turns "
                                                "(out of the targets' way)")
    reach_timeout_s: float = param(4.0, min=0.1, unit="s", help="longest reach")
    settle_m: float = param(0.015, min=0.0, unit="m", help="reach ends within this of its goal")
    idle_frame_every: int = param(3, min=1, max=1000,
                                  help="while neither player moves (the robot's "
                                       "return, waiting), look every n-th step only")
    turn_gap_s: float = param(0.2, min=0.0, max=5.0, unit="s",
                              help="turn mode: the robot starts this long after it saw the "
                                   "partner's hand come to rest")
    hand_feedback: bool = param(True, help="correct the reach by where the eyes see the hand "
                                           "marker against where the arm model puts it (cancels "
                                           "head and arm model errors near the target)")
    self_calibration: bool = param(True, help="correct every stereo point (targets, hands) "
                                   "with the fixation correction fitted to the arm-head map's "
                                   "babbled pairs, as near_space_map and the grasp stages do "
                                   "(needs the arm_head_map product; without it, the head "
                                   "model's points as they are)")
    hold_s: float = param(0.3, min=0.0, unit="s", help="the palm stays at the goal this long")
    neck_gain: float = param(0.2, min=0.0, max=1.0, help="neck's share of a gaze shift per step")
    gaze_target_weight: float = param(0.35, min=0.0, max=1.0,
                                      help="during the partner's turn the gaze is this far from "
                                           "the hand towards the targets' centre")
    round_timeout_s: float = param(25.0, min=1.0, unit="s", help="longest round")


class ImitateReachStage(Stage):
    name = "imitate_reach"
    topics = TOPICS
    Params = ImitateReachParams
    requires = ()
    provides = ()
    robot_needs = {"groups": ("head", "eyes", "arm"), "cameras": ("left", "right"),
                   "tips": ("left_eye", "right_eye", "hand", "hand_marker")}
    default_gate = {"goal_accuracy": {"min": 0.95}, "decision_time_frac": {"max": 0.6},
                    "anticipation_rate": {"min": 0.8}, "targets_per_round_min": {"min": 3}}
    summary = "predict a demonstrator's reaching goal from the eyes and reach for it, " \
              "before the demonstrator's hand arrives"

    @classmethod
    def check_params(cls, params, scene, robot) -> list[tuple[str, str]]:
        problems = []
        objects = {o.name: o for o in scene.objects}
        missing = [t for t in params.targets if t not in objects]
        if missing:
            problems.append(("targets", f"no scene object named {missing}"))
        colours = [objects[t].colour for t in params.targets if t in objects]
        if len(set(colours)) != len(colours):
            problems.append(("targets", f"targets need distinct colours, got {colours}"))
        if "skin" in colours:
            problems.append(("targets", "a skin-coloured target would be taken for the hand"))
        lo_hi = params.targets_per_round
        if len(lo_hi) != 2 or not 2 <= lo_hi[0] <= lo_hi[1] <= len(params.targets):
            problems.append(("targets_per_round", f"expected (min, max) with 2 <= min <= max <= "
                             f"{len(params.targets)} (the number of targets), got {list(lo_hi)}"))
        if len(params.target_region_m) != 4:
            problems.append(("target_region_m", "expected (x_min, x_max, y_min, y_max)"))
        for key in ("switch_at_range", "speed_range_m_s", "lateral_curvature_range"):
            values = getattr(params, key)
            if len(values) != 2 or values[0] > values[1]:
                problems.append((key, f"expected (min, max), got {list(values)}"))
        if len(params.rest_hand_m) != 3:
            problems.append(("rest_hand_m", "expected (x, y, z)"))
        if scene.demonstrator is None:
            problems.append(("targets", "the scene has no demonstrator: set scene.demonstrator"))
        if "arm" not in robot.groups or "hand" not in robot.tips:
            problems.append(("controller", "the robot needs an `arm` group and a `hand` tip"))
        if params.vite_alpha < 4 * params.vite_beta - 1e-12:
            problems.append(("vite_alpha", f"alpha {params.vite_alpha} < 4 beta "
                             f"({4 * params.vite_beta}): the reach would overshoot"))
        return problems

    @classmethod
    def metric_names(cls, params) -> tuple[str, ...]:
        return scoring.METRICS

    @classmethod
    def metric_help(cls):
        return scoring.METRIC_HELP

    def __init__(self, params: ImitateReachParams, ctx) -> None:
        super().__init__(params, ctx)
        self.player: RobotPlayer | None = None

    def _player(self, ctx) -> RobotPlayer:
        from devstages.palette import COLOURS, DEMONSTRATOR_HAND_COLOUR, HAND_MARKER_COLOUR

        p, world = self.params, ctx.world
        colours = {t: COLOURS[world.experimenter.object_spec(t).colour] for t in p.targets}
        gains = ReachingGains(controller=p.controller, alpha=p.vite_alpha, beta=p.vite_beta,
                              cartesian_influence=p.cartesian_influence)
        cfg = PlayerConfig(
            control_period_s=p.control_period_s, response=p.response,
            acting_predictor=p.predictor, threshold_m=p.threshold_m, engage_m=p.engage_m,
            direction_concentration=p.direction_concentration,
            direction_memory_s=p.direction_memory_s, decide_probability=p.decide_probability,
            hover_m=p.hover_m, gains=gains, rest_hand_m=p.rest_hand_m,
            reach_timeout_s=p.reach_timeout_s, settle_m=p.settle_m, hold_s=p.hold_s,
            neck_gain=p.neck_gain, gaze_target_weight=p.gaze_target_weight,
            idle_frame_every=p.idle_frame_every, hand_feedback=p.hand_feedback,
            turn_gap_s=p.turn_gap_s, over_m=p.over_m, lookahead_s=p.lookahead_s,
            lookahead_threshold_m=p.lookahead_threshold_m, lookahead_margin_m=p.lookahead_margin_m)
        marker = COLOURS[HAND_MARKER_COLOUR] if "hand_marker" in world.robot.tips else None
        return RobotPlayer(world, cfg, colours, COLOURS[DEMONSTRATOR_HAND_COLOUR], ctx.rng,
                           marker_rgb=marker, correction=self._correction(ctx))

    def _correction(self, ctx):
        """What babbling taught about the head model (None: no arm-head map to learn from)."""
        from devstages.perception.head_calibration import correction_from_babbling

        ahm = ctx.products.get("arm_head_map")
        if not self.params.self_calibration or ahm is None or ahm.samples == 0 or \
                "hand_marker" not in ctx.world.robot.tips:
            return None
        correction = correction_from_babbling(ahm, ctx.world.chain("hand_marker"))
        ctx.log("fixation_correction", correction.as_dict())
        return correction

    def run(self, ctx, attempt: int) -> dict[str, float]:
        p, world = self.params, ctx.world
        # the demonstrations depend on the seed only, not on what the robot does: runs with
        # other predictors or responses see the same layouts and scripts (paired comparisons)
        rng = np.random.default_rng(int(ctx.rng.integers(2 ** 62)))
        if world.demonstrator is None:
            raise ValueError("imitate_reach: the scene has no demonstrator (scene.demonstrator)")
        if self.player is None:
            self.player = self._player(ctx)
        player = self.player
        images_before = player.images_rendered
        wall_rounds = scoring.RoundScores()
        self._setup_trial_start(world)
        for k in range(p.rounds):
            script = self._setup_trial_round(world, player, rng, k)
            player.new_round()
            trace = self._play_round(ctx, player, script)
            scores = scoring.score_round(script, trace, player.record, p)
            wall_rounds.add(scores)
            ctx.log("round", loggable_round({"round": k, "attempt": attempt, **script.message()},
                                            scores))
            ctx.progress(k + 1, p.rounds, **wall_rounds.gate_view())
        metrics = wall_rounds.metrics(p)
        metrics["images_rendered"] = float(player.images_rendered - images_before)
        metrics["rest_reachable"] = float(player.rest_reachable)
        plot_goals(ctx, wall_rounds, p)
        return metrics

    # ---- trial set-up (the experimenter and the demonstrator's script: may read truth) ----------
    def _setup_trial_start(self, world) -> None:
        """The game starts with the robot's arm at rest and the demonstrator at rest."""
        world.set_joints("arm", self.player.rest_posture_rad)
        world.demonstrator.reset()
        world.step(2)

    def _setup_trial_round(self, world, player: RobotPlayer, rng, k: int) -> scoring.RoundScript:
        """Lay out the targets where both can reach them and queue the demonstration."""
        p = self.params
        n_targets = int(rng.integers(p.targets_per_round[0], p.targets_per_round[1] + 1))
        chosen = list(rng.choice(p.targets, size=n_targets, replace=False))
        x0, x1, y0, y1 = p.target_region_m
        layout: dict[str, np.ndarray] = {}
        while n_targets >= 2 and not layout:  # whole layouts are drawn; fewer if none fits
            for _ in range(300):
                points = [world.experimenter.resting_position_m(
                    name, rng.uniform(x0, x1), rng.uniform(y0, y1)) for name in chosen]
                if all(np.linalg.norm(a[:2] - b[:2]) >= p.min_separation_m
                       for i, a in enumerate(points) for b in points[i + 1:]) and \
                        all(self._both_reach(world, player, q) for q in points):
                    layout = dict(zip(chosen, points))
                    break
            else:
                chosen, n_targets = chosen[:-1], n_targets - 1
        if not layout:
            raise ValueError("imitate_reach: no two targets fit target_region_m "
                             f"{list(p.target_region_m)} at min_separation_m "
                             f"{p.min_separation_m} where both the robot and the demonstrator "
                             "reach; widen the region or lower the separation")
        for name in p.targets:
            if name in layout:
                world.experimenter.place(name, layout[name])
            else:
                world.experimenter.hide(name)
        goal = str(chosen[int(rng.integers(n_targets))])
        switch_to = ""
        if n_targets > 1 and rng.random() < p.switch_fraction:
            switch_to = str(rng.choice([c for c in chosen if c != goal]))
        speed = float(rng.uniform(*p.speed_range_m_s))
        lateral = float(rng.uniform(*p.lateral_curvature_range))
        switch_at = float(rng.uniform(*p.switch_at_range))
        demo = world.demonstrator
        demo.play([{"action": "pause", "duration_s": 0.5}])  # the robot sees the new layout
        demo.reach_for(goal, peak_speed_m_s=speed, lateral_curvature=lateral,
                       switch_to=switch_to, switch_at_frac=switch_at)
        demo.play([{"action": "rest"}])
        demo.wait_for_robot(timeout_s=p.reach_timeout_s + 6.0)
        return scoring.RoundScript(k, {n: v.copy() for n, v in layout.items()}, goal, switch_to,
                                   speed, lateral, switch_at, len(demo.timeline))

    def _both_reach(self, world, player: RobotPlayer, point: np.ndarray) -> bool:
        from devstages.control.ik import nearest_ik

        hover = point + np.array([0.0, 0.0, self.params.hover_m])
        robot_ok = nearest_ik(player.model_chain, hover, player.rest_posture_rad, restarts=2).reachable
        return robot_ok and world.demonstrator.can_reach(hover)

    # ---- one round ----------------------------------------------------------------------------
    def _play_round(self, ctx, player: RobotPlayer, script) -> scoring.Trace:
        p, world = self.params, ctx.world
        trace = scoring.Trace()
        start = world.time_s
        while world.time_s - start < p.round_timeout_s:
            player.step(ctx)
            self._measure_step(world, trace, script)
            if player.turn_done and not world.demonstrator.busy:
                break
            if player.phase == "watch" and not world.demonstrator.busy and \
                    world.time_s - start > 1.0:
                break  # the demonstrator gave up waiting: the robot never acted
        trace.timeline = self._measure_timeline(world, script)
        return trace

    def _measure_step(self, world, trace: scoring.Trace, script) -> None:
        truth = world.truth
        trace.t_s.append(world.time_s)
        trace.partner_hand_m.append(truth.demonstrator_hand_position())
        trace.palm_m.append(truth.hand_position())
        trace.targets_m.append({n: truth.object_position(n) for n in script.layout})
        hand = self.player.tracks.tracks["hand"]
        trace.hand_track_m.append(hand.position_m if hand.active else None)

    def _measure_timeline(self, world, script) -> list[dict]:
        return list(world.demonstrator.timeline[script.timeline_start:])
