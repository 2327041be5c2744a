"""The robot's side of the reaching-imitation game (stage `imitate_reach`): eyes, prediction, arm.

Everything here works from the robot's own senses: eye images (blobs -> stereo -> Kalman tracks
of the partner's hand and the candidate targets), its read joints and its own kinematic model.
Once per control period `RobotPlayer.step`:

1. tracks every colour of interest (`StereoTracks`);
2. follows the partner's turn (`PartnerWatcher`): turn start, arrival at a goal, back at rest;
3. while the partner's hand is on its way to a goal, updates both goal predictors on the same
   tracks, the acting one and the other (for a paired comparison);
4. decides when to act (`TurnPolicy`) and reaches for the predicted target with the multimodal
   VITE controller on its own arm chain, the target's stereo estimate as r_T (retargeted every
   step, so a changed decision or a moved target is followed smoothly: D5.2 Figure 5);
5. holds, returns its arm to rest with a joint-space VITE, and ends its turn;
6. points eyes and neck: at the partner's hand (with the targets in view) during the partner's
   turn, at its own goal during its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, head_model_from_world
from devstages.control.ik import nearest_ik
from devstages.control.multimodal import MultimodalReacher, ReachingGains
from devstages.control.turn_taking import PartnerWatcher, TurnPolicy
from devstages.control.vite import Vite
from devstages.perception.goal_prediction import (DirectionPredictor, LookaheadPredictor,
                                                  NearestTargetPredictor)
from devstages.perception.multi_tracker import StereoView
from devstages.perception.proprioception import FilteredJoints
from devstages.perception.skin import SKIN_MODEL
from devstages.perception.stereo_tracks import ColourModel, StereoTracks
from devstages.stages.imitate_reach.body import blocked_joint, bounded_at
from devstages.stages.imitate_reach.topics import loggable_goals, loggable_tracks

HAND = "hand"  # the partner's hand track
OWN_HAND = "own_hand_marker"  # the robot's own hand marker, for the visual correction
ARM = "arm"
SELF_OCCLUSION_M = 0.2  # targets nearer the robot's own hand than this are not measured
OWN_HAND_NEAR_M = 0.15  # a partner's hand nearer the robot's own than this is no evidence
GAZE_DEADBAND_M = 0.03  # the gaze moves only when its aim point moved farther than this
MAX_EYE_ARM_OFFSET_M = 0.1  # a larger eye-arm disagreement is a misdetection
BLOCKED_LAG_RAD = 0.05  # a joint this far from its command when the reach ends is blocked
#                         (a free arm ends within 0.035 rad, encoder noise included)
BODY_MARGIN_RAD = 0.05  # a learnt body limit stops this short of where the arm was stopped
MAX_REPLANS = 2  # reaches again after a block at most this often per round


@dataclass
class PlayerConfig:
    control_period_s: float
    response: str
    acting_predictor: str
    threshold_m: float
    engage_m: float
    direction_concentration: float
    direction_memory_s: float
    decide_probability: float
    hover_m: float
    gains: ReachingGains
    rest_hand_m: tuple[float, ...]
    reach_timeout_s: float
    settle_m: float
    hold_s: float
    neck_gain: float
    gaze_target_weight: float
    idle_frame_every: int = 1
    hand_feedback: bool = True
    turn_gap_s: float = 0.2
    over_m: float = 0.05
    lookahead_s: float = 0.3
    lookahead_threshold_m: float = 0.1
    lookahead_margin_m: float = 0.03


@dataclass
class RobotRecord:
    """What the robot did in one round, by its own clock (for logs and metrics)."""

    decisions: dict[str, list[tuple[float, str]]] = field(default_factory=dict)
    reach_start_s: float | None = None
    reach_end_s: float | None = None
    turn_end_s: float | None = None
    reach_goal: str | None = None
    reach_target_m: np.ndarray | None = None  # the palm's goal as the robot saw it, at the end
    arm_lag_rad: float | None = None  # largest |command - reading| of the arm at the reach's end
    vite_targets: list[tuple[float, str]] = field(default_factory=list)
    blocked: int = 0  # times the arm was found blocked and the reach planned again
    joint_velocity_rad: list[np.ndarray] = field(default_factory=list)  # per step, while reaching


class RobotPlayer:
    def __init__(self, world, cfg: PlayerConfig, target_colours: dict[str, tuple], skin_rgb,
                 rng: np.random.Generator, marker_rgb=None, correction=None) -> None:
        self.world = world
        self.cfg = cfg
        self.head = head_model_from_world(world)
        self.steps_per_control = max(1, int(round(cfg.control_period_s / world.dt_s)))
        self.dt_s = self.steps_per_control * world.dt_s
        models = {HAND: ColourModel(tuple(skin_rgb), **SKIN_MODEL)}
        models.update({name: ColourModel(tuple(rgb)) for name, rgb in target_colours.items()})
        if marker_rgb is not None:
            models[OWN_HAND] = ColourModel(tuple(marker_rgb))
        self.target_names = tuple(target_colours)
        # every stereo point through the self-calibration babbling taught (the head model alone
        # puts the table's targets ~8 % of their distance off: 4-6 cm)
        self.correction = correction
        self.tracks = StereoTracks(self.head, self.dt_s, models, moving=(HAND, OWN_HAND),
                                   correct_m=None if correction is None else correction.apply)
        self.marker_chain = world.chain("hand_marker") if marker_rgb is not None else None
        self.eye_to_arm_m: np.ndarray | None = None  # learnt offset, eyes' frame -> arm model
        self.partner = PartnerWatcher()
        self.policy = TurnPolicy(cfg.response)
        self.predictors = {
            "nearest": NearestTargetPredictor(engage_m=cfg.engage_m, threshold_m=cfg.threshold_m),
            # the posterior is its own criterion of engagement: it may decide once the partner's
            # turn has started (D5.2's rule waits until the movement is well engaged)
            "direction": DirectionPredictor(engage_m=0.0,
                                            concentration=cfg.direction_concentration,
                                            memory_s=cfg.direction_memory_s,
                                            decide_probability=cfg.decide_probability),
            "lookahead": LookaheadPredictor(engage_m=cfg.engage_m,
                                            threshold_m=cfg.lookahead_threshold_m,
                                            margin_m=cfg.lookahead_margin_m,
                                            over_m=cfg.over_m, lookahead_s=cfg.lookahead_s)}
        self.model_chain = world.chain("hand")  # the arm model as the robot was given it
        self.chain = self.model_chain  # ... bounded further where the arm meets the body
        self._rng = rng
        self.reacher = MultimodalReacher(self.chain, cfg.gains, rng=rng)
        q_home = np.asarray(world.home()[ARM], dtype=float)
        rest = nearest_ik(self.chain, np.asarray(cfg.rest_hand_m, float), q_home, rng=rng)
        self.rest_posture_rad = rest.q
        self.rest_reachable = rest.reachable
        self.images_rendered = 0
        self._aim: np.ndarray | None = None
        self._steps = 0
        self.filtered_head = FilteredJoints(world, (NECK, EYES))
        self.new_round()

    # ---- round bookkeeping --------------------------------------------------------------------
    def new_round(self) -> None:
        """A new round of the game: predictions and the robot's turn start afresh (the tracks and
        the partner's rest place carry over: the robot keeps watching)."""
        for p in self.predictors.values():
            p.reset()
        self.tracks.new_scene()
        self.phase = "watch"  # watch -> reach -> hold -> return -> done
        self.partner_turn_seen = False
        self.partner_turn_over = False
        self._partner_turn_end_s = -np.inf
        self.record = RobotRecord(decisions={n: [] for n in self.predictors})
        self._hold_since_s: float | None = None
        self._return_vite: Vite | None = None
        self._reach_started_s: float | None = None
        self._reach_clock_s = 0.0

    @property
    def turn_done(self) -> bool:
        return self.phase == "done"

    def acting_goal(self) -> str | None:
        return self.predictors[self.cfg.acting_predictor].goal

    # ---- one control period -------------------------------------------------------------------
    def step(self, ctx) -> dict:
        world = self.world
        t = world.time_s
        self._steps += 1
        if self._steps % self._frame_every():
            # nothing on the table needs every frame now (rendering is most of the cost)
            self.tracks.coast()
            self._act(ctx, t, {})
            world.step(self.steps_per_control)
            return {"event": None, "phase": self.phase}
        q_neck, q_eyes = self._head_joints()
        images = world.render_eyes()
        self.images_rendered += 1
        tracks = self.tracks.update(images, q_neck, q_eyes, self._behind_own_arm())
        hand = tracks[HAND]
        # a target seen in this round stays a candidate while hidden (the partner's hand covers
        # its goal as it arrives); one put away is never seen, so never a candidate
        targets = {n: tracks[n].position_m for n in self.target_names
                   if tracks[n].active and tracks[n].seen_in_scene}
        event = self._watch_partner(t, hand, q_neck, q_eyes)
        estimates = self._predict_goals(ctx, t, hand, targets)
        self._act(ctx, t, targets)
        self._gaze(q_neck, q_eyes, targets)
        world.step(self.steps_per_control)
        ctx.log_images("eyes", images)
        ctx.log("tracks", loggable_tracks(tracks))
        if estimates:
            ctx.log("goal", loggable_goals(estimates))
        if event is not None:
            ctx.log("turn", {"event": event, "who": "partner", "t_s": t})
        return {"event": event, "phase": self.phase}

    def _watch_partner(self, t: float, hand, q_neck, q_eyes) -> str | None:
        """The partner's turn as the eyes see its hand ("turn_start", "turn_end" or None): a
        start seen while the robot watches starts the predictions afresh, an end after it
        closes the partner's turn."""
        event = None
        if hand.active:
            left, right = self.head.eye_poses(q_neck, q_eyes)
            event = self.partner.update(
                t, hand.position_m, hand.velocity_m_s, hand.seen,
                stereo=StereoView(left[:3, 3], right[:3, 3]))
        own_turn = self.phase != "watch"  # looking at its own goal, not at the partner
        if event == "turn_start" and not own_turn:
            self.partner_turn_seen = True
            for p in self.predictors.values():
                p.reset()
                # the movement began at the rest place (seen late when it heads along the sight)
                p.start_m = None if self.partner.rest_m is None else self.partner.rest_m.copy()
        if event == "turn_end" and self.partner_turn_seen:
            self.partner_turn_over = True
            self._partner_turn_end_s = t
        return event

    def _predict_goals(self, ctx, t: float, hand, targets: dict) -> dict:
        """Each predictor's estimate of the partner's goal (name -> estimate), while the
        partner's hand is on its way to a goal (and, when anticipating, also while the robot
        already reaches: a switch of goal is followed); its changes of mind logged."""
        cfg = self.cfg
        own_turn = self.phase != "watch"
        estimates = {}
        predicting = self.partner.acting and not self.partner.arrived and self.partner_turn_seen \
            and (not own_turn or cfg.response == "anticipate") and not self.partner_turn_over
        if hand.active and predicting and targets and not self._near_own_hand(hand.position_m):
            for name, p in self.predictors.items():
                before = p.goal
                estimates[name] = p.update(t, hand.position_m, hand.velocity_m_s, targets)
                if p.goal != before:
                    self.record.decisions[name].append((t, p.goal))
                    ctx.log("decision", {"predictor": name, "goal": p.goal, "t_s": t,
                                         "acting": name == cfg.acting_predictor})
                    ctx.log_beliefs(f"predicted_goal_{name}", [] if p.goal not in targets else [
                        {"id": p.goal, "position_m": targets[p.goal], "label": name}])
        return estimates

    def _own_hand_m(self) -> np.ndarray | None:
        """Where the robot's own hand is by its arm model (None while it watches at rest)."""
        if self.phase not in ("reach", "hold", "return"):
            return None
        return self.reacher.x if self.phase != "return" else self.chain.position(
            self._return_vite.position)

    def _near_own_hand(self, partner_m: np.ndarray) -> bool:
        """The partner's hand is next to the robot's own (both near one target when the robot
        anticipates): its blob is partly hidden by the robot's arm and its stereo point drifts,
        so it is no evidence of the goal."""
        own = self._own_hand_m()
        return own is not None and float(np.linalg.norm(own - partner_m)) < OWN_HAND_NEAR_M

    def _behind_own_arm(self) -> frozenset:
        """Targets the robot's own hand (its model, from the arm commands) is near: their blobs
        are partly hidden by its arm and their centroids are off, so they are not measured."""
        hand = self._own_hand_m()
        if hand is None:
            return frozenset()
        return frozenset(n for n in self.target_names if self.tracks.tracks[n].active and float(
            np.linalg.norm(self.tracks.tracks[n].position_m - hand)) < SELF_OCCLUSION_M)

    def _head_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Head angles filtered with the commands sent (encoder noise of 0.005 rad on the eye
        pans would move a stereo point 0.5 m away by about 2 cm from frame to frame)."""
        return self.filtered_head.read()

    def _frame_every(self) -> int:
        """Look every control period while the partner's hand goes for a goal (the predictors'
        input), every second one while only static targets matter or the partner may start,
        every `idle_frame_every`-th while the robot returns with the partner at rest."""
        if self.partner.acting and not self.partner.arrived:
            return 1
        if self.phase in ("return", "done") and self.partner.at_rest:
            return self.cfg.idle_frame_every
        return min(2, self.cfg.idle_frame_every)

    # ---- the arm ---------------------------------------------------------------------------------
    def _goal_point(self, goal: str, targets: dict) -> np.ndarray | None:
        """The pre-grasp point as the eyes see it (kept while the robot's own arm hides it)."""
        track = self.tracks.tracks[goal]
        if not track.active:
            return None
        point = track.position_m.copy()
        point[2] += self.cfg.hover_m
        return point

    def _arm_goal(self, point: np.ndarray) -> np.ndarray:
        """The eyes' point in the arm model's frame: where the eyes see the hand marker and where
        the arm model puts it differ by the (unknown) head and arm model errors; near the hand
        the same offset holds for the target, so adding it cancels both (hand-eye feedback)."""
        return point if self.eye_to_arm_m is None else point + self.eye_to_arm_m

    def _learn_eye_to_arm(self) -> None:
        if self.marker_chain is None or not self.cfg.hand_feedback:
            return
        marker = self.tracks.tracks[OWN_HAND]
        if marker.measured_m is None:
            return
        q = self.world.read_joints(ARM)
        offset = self.marker_chain.position(q) - marker.measured_m
        if float(np.linalg.norm(offset)) > MAX_EYE_ARM_OFFSET_M:
            return  # not the marker (or a bad triangulation)
        self.eye_to_arm_m = offset if self.eye_to_arm_m is None else \
            0.7 * self.eye_to_arm_m + 0.3 * offset

    def _act(self, ctx, t: float, targets: dict) -> None:
        cfg, world = self.cfg, self.world
        goal = self.acting_goal()
        if self.phase == "watch":
            # a short gap after the partner's turn: "still" is seen while a minimum-jerk hand
            # still creeps the last millimetres home
            turn_over = self.partner_turn_over and t - self._partner_turn_end_s >= cfg.turn_gap_s
            if goal is not None and self.policy.may_act(self.partner, True, turn_over):
                point = self._goal_point(goal, targets)
                if point is not None:
                    self.eye_to_arm_m = None
                    self.reacher.start(world.read_joints(ARM), self._arm_goal(point))
                    self.phase, self.record.reach_start_s = "reach", t
                    self._reach_clock_s = t
                    self.record.reach_goal = goal
                    self.record.vite_targets.append((t, goal))
                    ctx.log("turn", {"event": "turn_start", "who": "robot", "t_s": t,
                                     "goal": goal})
        if self.phase == "reach":
            if goal is not None and goal != self.record.reach_goal:  # the decision changed
                self.record.reach_goal = goal
                self.record.vite_targets.append((t, goal))
            self._learn_eye_to_arm()
            point = self._goal_point(self.record.reach_goal, targets)
            if point is not None:
                self.reacher.set_target(self._arm_goal(point))
            before = self.reacher.theta.copy()
            world.command_joints(ARM, self.reacher.step())
            self.record.joint_velocity_rad.append((self.reacher.theta - before) / self.dt_s)
            ctx.log("reach", {"goal": self.record.reach_goal,
                              "target_m": self.reacher.target.round(4).tolist(),
                              "model_hand_m": self.reacher.x.round(4).tolist(),
                              "error_m": round(self.reacher.error_m, 4)})
            speed = float(np.linalg.norm(self.reacher.v_x)) / self.dt_s
            settled = self.reacher.error_m < cfg.settle_m and speed < 0.01
            partner_moving = cfg.response == "anticipate" and self.partner.acting \
                and not self.partner.arrived
            timeout = t - self._reach_clock_s > cfg.reach_timeout_s
            if (settled and not partner_moving) or timeout:
                if self._reach_again_if_blocked(ctx, t):
                    return
                self.phase, self._hold_since_s = "hold", t
                self.record.reach_end_s = t
                self.record.reach_target_m = self.reacher.target.copy()
                # proprioception: how far the arm lags its command (blocked by something?)
                self.record.arm_lag_rad = float(np.max(np.abs(
                    world.commanded_joints(ARM) - world.read_joints(ARM))))
        elif self.phase == "hold":
            if t - self._hold_since_s >= cfg.hold_s:
                self.phase = "return"
                self._return_vite = Vite(self.reacher.theta.copy(), self.rest_posture_rad,
                                         alpha=cfg.gains.alpha, beta=cfg.gains.beta)
        elif self.phase == "return":
            q = self._return_vite.step()
            world.command_joints(ARM, q)
            if float(np.max(np.abs(q - self.rest_posture_rad))) < 0.02:
                self.phase, self.record.turn_end_s = "done", t
                ctx.log("turn", {"event": "turn_end", "who": "robot", "t_s": t})

    def _reach_again_if_blocked(self, ctx, t: float) -> bool:
        """The model says the hand is there; if a joint is far from its command the arm was
        stopped by the body: learn that limit and reach again from where the arm is."""
        if self.record.blocked >= MAX_REPLANS:
            return False
        q = self.world.read_joints(ARM)
        block = blocked_joint(self.world.commanded_joints(ARM), q, BLOCKED_LAG_RAD)
        if block is None:
            return False
        self.chain = bounded_at(self.chain, block, BODY_MARGIN_RAD)
        target = self.reacher.target.copy()
        self.reacher = MultimodalReacher(self.chain, self.cfg.gains, rng=self._rng)
        self.reacher.start(q, target)
        self.record.blocked += 1
        self._reach_clock_s = t
        ctx.log("reach_blocked", {"t_s": t, "joint": self.chain.joint_names[block.joint],
                                  "command_rad": round(block.command_rad, 4),
                                  "reading_rad": round(block.reading_rad, 4),
                                  "lower_rad": [round(float(v), 4) for v in self.chain.lower],
                                  "upper_rad": [round(float(v), 4) for v in self.chain.upper]})
        return True

    # ---- the eyes ------------------------------------------------------------------------------
    def _gaze(self, q_neck, q_eyes, targets: dict) -> None:
        cfg = self.cfg
        hand = self.tracks.tracks[HAND]
        aim = None
        if self.phase in ("reach", "hold") and self.record.reach_goal is not None:
            aim = self._goal_point(self.record.reach_goal, targets)
        else:
            # the partner's hand, or where it rests when it is out of sight, with the targets
            partner = hand.position_m if hand.active else self.partner.rest_m
            points = list(targets.values())
            centre = np.mean(points, axis=0) if points else None
            if partner is not None and centre is not None:
                aim = (1 - cfg.gaze_target_weight) * partner + cfg.gaze_target_weight * centre
            else:
                aim = partner if partner is not None else centre
        if aim is None:
            return  # keep looking where the head looks until something is seen
        if self._aim is not None and float(np.linalg.norm(aim - self._aim)) < GAZE_DEADBAND_M:
            return  # steady eyes: re-aiming at every jitter would re-pixelate the blobs
        self._aim = aim
        neck_goal = solve_neck(self.head, aim, q_neck, iterations=2)
        neck_cmd = q_neck + cfg.neck_gain * (neck_goal - q_neck)
        eyes_cmd = solve_eyes(self.head, aim, neck_cmd, q_eyes, iterations=2)
        self.world.command_joints(NECK, neck_cmd)
        self.world.command_joints(EYES, eyes_cmd)
