"""The game of turns for `imitate_task` (D5.2 section 3): the robot looks at the demonstrator,
sees its hand go out and come back to rest (its eyes, a skin-colour track, `PartnerWatcher`),
and only then takes its own turn. The script is never asked whether the turn is over.

Each task opens with the demonstrator ending its turn: hand still at rest, out over its side
of the table ("your turn"), back to rest. `watch_partner` renders frames until the watcher
reports `turn_end` after a `turn_start`, or the timeout.
"""

from __future__ import annotations

import numpy as np

from devstages.control.gaze import solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, head_model_from_world
from devstages.control.turn_taking import PartnerWatcher
from devstages.perception.proprioception import FilteredJoints
from devstages.perception.skin import SKIN_MODEL
from devstages.perception.stereo_tracks import ColourModel, StereoTracks
from devstages.sim.scene_config import COLOURS, DEMONSTRATOR_HAND_COLOUR, DemoStepConfig

HAND = "partner_hand"


def turn_script(rest_hand_m, pause_s: float, out_m: float) -> list:
    """The demonstrator's end of turn: still at rest, hand out over its side, back to rest."""
    rest = np.asarray(rest_hand_m, float)
    out = rest + np.array([-out_m, 0.0, -0.04])
    return [DemoStepConfig(action="pause", duration_s=pause_s),
            DemoStepConfig(action="reach", position_m=tuple(float(v) for v in out),
                           duration_s=0.6),
            DemoStepConfig(action="pause", duration_s=0.2),
            DemoStepConfig(action="rest", duration_s=0.6)]


class TurnWatcher:
    """The robot's eyes on its partner: head on the partner's side, hand tracked in stereo."""

    def __init__(self, world, period_s: float, look_at_m) -> None:
        self.world = world
        self.head = head_model_from_world(world)
        self.steps = max(1, int(round(period_s / world.dt_s)))
        self.look_at_m = np.asarray(look_at_m, float)
        models = {HAND: ColourModel(tuple(COLOURS[DEMONSTRATOR_HAND_COLOUR]), **SKIN_MODEL)}
        self.tracks = StereoTracks(self.head, self.steps * world.dt_s, models, moving=(HAND,))
        self.partner = PartnerWatcher()
        self.filtered = FilteredJoints(world, (NECK, EYES))
        self.images = 0

    def look_at_partner(self) -> None:
        world = self.world
        q_neck = solve_neck(self.head, self.look_at_m, world.read_joints(NECK), iterations=10)
        q_eyes = solve_eyes(self.head, self.look_at_m, q_neck, self.head.eyes_rest_rad,
                            iterations=10)
        world.command_joints(NECK, q_neck)
        world.command_joints(EYES, q_eyes)
        world.step(int(round(0.4 / world.dt_s)))

    def watch(self, ctx, timeout_s: float, confirm_s: float = 0.0) -> dict:
        """Frames until the partner's turn is seen to end and the hand is seen to stay at rest
        for `confirm_s` more (a hand judged back at rest while it still glides into place:
        under realistic sensing the rest place is wider, so the end of a min-jerk return
        already looks like rest); {seen_end, t_end_s, frames}."""
        world = self.world
        self.look_at_partner()
        self.tracks.new_scene()
        start = world.time_s
        started, ended_at = False, None
        out = {"seen_end": False, "t_end_s": None, "frames": 0}
        while world.time_s - start < timeout_s:
            q_neck, q_eyes = self.filtered.read()
            images = world.render_eyes()
            self.images += 1
            out["frames"] += 1
            hand = self.tracks.update(images, q_neck, q_eyes)[HAND]
            event = None
            if hand.active:
                left, right = self.head.eye_poses(q_neck, q_eyes)
                event = self.partner.update(world.time_s, hand.position_m, hand.velocity_m_s,
                                            hand.seen, view_from_m=0.5 * (left[:3, 3]
                                                                          + right[:3, 3]))
            ctx.log_images("eyes", images)
            if event is not None:
                ctx.log("turn", {"event": event, "who": "partner", "t_s": world.time_s})
            if event == "turn_start":
                started, ended_at = True, None  # (moving again: not over yet)
            if started and event == "turn_end":
                ended_at = float(world.time_s)
            if ended_at is not None and world.time_s - ended_at >= confirm_s - 1e-9:
                out.update(seen_end=True, t_end_s=ended_at)
                break
            world.step(self.steps)
        return out
