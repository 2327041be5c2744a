"""Turn-taking (D5.2 section 3: imitation as communication): whose turn it is, seen from the eyes.

`PartnerWatcher` follows the partner's tracked hand (position and Kalman velocity, the robot's
own estimates) through the phases of its turn:

    rest --(hand leaves its rest place)--> acting --(hand still, away from rest)--> arrived
    acting | arrived --(hand still, back at its rest place)--> rest

and reports each change as an event: `turn_start` (rest -> acting), `arrived` (the demonstration's
end as the robot sees it: the hand stopped at its goal) and `turn_end` (back at rest). The rest
place is learnt: wherever the hand stays still at the start, refreshed every time it rests there.
"Still" is judged from positions (the RMS spread of the last `still_s` under `still_radius_m`),
not from the Kalman velocity, which stereo jitter at 0.6 m makes noisier.

Stereo errs mostly in depth: under pixel noise the estimate of a resting hand 0.6-0.8 m away
jumps by 5-10 cm along the line of sight from frame to frame, while its direction (what the
pixels say) is good to millimetres. Given where the eyes are (`view_from_m`), every distance the
watcher judges (left rest, back at rest, still) weighs the along-sight part by `depth_weight`
and the across-sight part fully; an outreach to the table ahead changes the hand's direction by
tens of degrees, so it is still seen at once. A hand that goes straight along the sight is
the exception: "back at rest" and "arrived at a goal" also ask the plain distance of the still
window's mean (0.3 s of frames: its depth noise is a third) so that a hand half-way home along
the sight is not taken to be at rest. Without `view_from_m`, plain distances.

`TurnPolicy` says when the robot may act: `turn` waits for the partner's `turn_end` (the game of
turns), `anticipate` acts on the first goal decision (D5.2's "start his movement before the
end of the demonstration", overlapping the partner's turn by design).
A module of its own so every imitation stage (reaching, tasks) plays the same game.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.perception.multi_tracker import StereoView

RESPONSES = ("turn", "anticipate")


@dataclass
class PartnerWatcher:
    still_s: float = 0.3  # the hand is still when over this long ...
    still_radius_m: float = 0.02  # ... its positions' RMS spread is under this (stereo depth of
    #                               a hand 0.6 m away jitters by 1-3 cm under pixel noise)
    leave_m: float = 0.08  # hand this far from its rest place: the turn has started
    rest_radius_m: float = 0.05  # back within this of the rest place: at rest
    min_reach_m: float = 0.15  # a stop nearer the rest place than this is no arrival at a goal
    depth_weight: float = 0.25  # along-sight share of a distance (stereo depth is the noisy part)
    phase: str = "unknown"
    rest_m: np.ndarray | None = None
    events: list[tuple[float, str]] = field(default_factory=list)
    arrived: bool = False  # the hand stopped at a goal since the turn started
    _window: list[tuple[float, np.ndarray]] = field(default_factory=list)
    _arrival_m: np.ndarray | None = None
    _sight: np.ndarray | None = None  # unit line of sight to the hand (None: plain distances)
    _rest_weight: float | None = None  # the along-sight weight while learning the rest place

    def reset(self) -> None:
        self.phase = "unknown"
        self.rest_m = None
        self.events = []
        self.arrived = False
        self._window = []
        self._arrival_m = None
        self._sight = None
        self._rest_weight = None

    def _distance(self, a: np.ndarray, b: np.ndarray, weight: float | None = None) -> float:
        """|a - b| with its along-sight part weighted by `depth_weight` (plain without a view)."""
        d = np.asarray(a, float) - np.asarray(b, float)
        if self._sight is None:
            return float(np.linalg.norm(d))
        along = float(d @ self._sight)
        across = d - along * self._sight
        w = self.depth_weight if weight is None else weight
        return float(np.sqrt(across @ across + (w * along) ** 2))

    def _still(self, t_s: float, hand: np.ndarray) -> bool:
        """Stillness from positions, not from the (noisier) velocity estimate. While the rest
        place is learnt or refreshed (nothing moves then but the stereo noise), the along-sight
        part is weighed as the eyes' baseline says it errs, when that is less than
        `depth_weight`: under 0.01 rad encoders and 10 grey levels a resting hand 0.65 m away
        jumps 10-15 cm in depth from frame to frame, was never still at 0.25, and the rest place
        was learnt at the first goal. Once the partner acts, `depth_weight` again: a hand coming
        home along the sight must not look still."""
        self._window.append((float(t_s), hand))
        while len(self._window) > 1 and t_s - self._window[1][0] >= self.still_s:
            self._window.pop(0)  # keep one sample at least still_s old
        if not self._window or t_s - self._window[0][0] < self.still_s - 1e-6:
            return False
        points = np.array([p for _, p in self._window])
        centre = points.mean(axis=0)
        weight = self._rest_weight if self.phase in ("unknown", "rest") else None
        spread = np.sqrt(np.mean([self._distance(p, centre, weight) ** 2 for p in points]))
        return float(spread) <= self.still_radius_m

    def _plain_spread(self) -> float:
        """RMS spread of the still window in plain distances: at a goal on the table (nearer
        the eyes, depth noise of millimetres) a hand still sliding along the sight is moving."""
        points = np.array([p for _, p in self._window])
        return float(np.sqrt(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=1))))

    def update(self, t_s: float, hand_m, hand_velocity_m_s=None, seen: bool = True,
               view_from_m=None, stereo: StereoView | None = None) -> str | None:
        """One observation of the hand (the robot's estimate); returns the event it caused.
        `view_from_m`: where the eyes are (the robot's model), to discount stereo depth;
        `stereo`: both eyes (instead of `view_from_m`), so that the rest place is learnt with
        the along-sight part weighed by the stereo depth/lateral error ratio."""
        if hand_m is None:
            return None
        hand = np.asarray(hand_m, dtype=float)
        if stereo is not None:
            view_from_m = stereo.centre_m
        if view_from_m is not None:
            sight = hand - np.asarray(view_from_m, dtype=float)
            norm = float(np.linalg.norm(sight))
            self._sight = sight / norm if norm > 1e-6 else None
            self._rest_weight = min(self.depth_weight, 1.0 / stereo.depth_ratio(hand)) \
                if stereo is not None and norm > 1e-6 else None
        still = self._still(t_s, hand)
        settled_m = np.mean([p for _, p in self._window], axis=0)  # mean of the still window
        away = self.rest_m is not None and self._distance(hand, self.rest_m) > self.leave_m
        at_rest = self.rest_m is not None and \
            self._distance(hand, self.rest_m) <= self._rest_radius() and \
            float(np.linalg.norm(settled_m - self.rest_m)) <= max(2 * self.rest_radius_m,
                                                                   self._rest_radius())
        event = None
        if self.phase == "unknown":
            if still:
                self.rest_m, self.phase = settled_m.copy(), "rest"
        elif self.phase == "rest":
            if still and at_rest:
                self.rest_m = 0.9 * self.rest_m + 0.1 * settled_m
            if away:
                self.phase, event = "acting", "turn_start"
                self.arrived, self._arrival_m = False, None
        elif self.phase in ("acting", "arrived"):
            if still and at_rest:
                self.phase, event = "rest", "turn_end"
            elif still and self.phase == "acting" and not self.arrived and \
                    float(np.linalg.norm(settled_m - self.rest_m)) >= self.min_reach_m and \
                    self._plain_spread() <= self.still_radius_m:
                self.phase, event = "arrived", "arrived"
                self.arrived = True
                self._arrival_m = settled_m.copy()
            elif self.phase == "arrived" and not still:
                self.phase = "acting"  # moving on, or on the way back
        if event is not None:
            self.events.append((float(t_s), event))
        return event

    def _rest_radius(self) -> float:
        """Back at rest: within `rest_radius_m` of the rest place, or (the estimate of a far
        hand shifts by centimetres with the gaze) much nearer it than the goal it went to."""
        if self._arrival_m is None or self.rest_m is None:
            return self.rest_radius_m
        return max(self.rest_radius_m, 0.35 * self._distance(self._arrival_m, self.rest_m))

    @property
    def acting(self) -> bool:
        return self.phase == "acting"

    @property
    def at_rest(self) -> bool:
        return self.phase == "rest"


@dataclass(frozen=True)
class TurnPolicy:
    response: str = "turn"  # one of RESPONSES

    def __post_init__(self) -> None:
        if self.response not in RESPONSES:
            raise ValueError(f"response {self.response!r} not in {RESPONSES}")

    def may_act(self, partner: PartnerWatcher, decided: bool, partner_turn_over: bool) -> bool:
        """May the robot start its own movement now?"""
        if not decided:
            return False
        if self.response == "anticipate":
            return True
        return partner_turn_over and partner.at_rest
