"""Parameters of stage `imitate_task` (imitation of tasks, D5.2 section 4.3): the visual grasp's
plus what the robot reproduces, where it may put objects, how it picks, carries and puts them
down, and the game of turns."""

from __future__ import annotations

from dataclasses import dataclass

from devstages.core.stage import param
from devstages.imitation.placement import VIEWPOINTS
from devstages.grasping.params import ServoParams

@dataclass(frozen=True)
class ImitateTaskParams(ServoParams):
    tasks: int = param(10, min=1, max=1000,
                       help="randomized tasks: the described demonstrations in turn, "
                            "each on a fresh layout of the robot's own objects")
    compare_open_loop: bool = param(False, help="(unused here) visual_grasp's paired baseline")
    approach_down_rad: float = param(0.9, min=0.0, max=1.5, unit="rad",
                                     help="grasp orientation: hand axis below the horizontal. "
                                          "Steeper than visual_grasp's 0.6 rad: among "
                                          "neighbours the forearm and open jaws then pass "
                                          "over, not through, what stands behind and beside "
                                          "the object (a shallow approach knocks a tall "
                                          "cylinder over on the way in)")
    viewpoint: str = param("demonstrator", choices=VIEWPOINTS,
                           help="whose relations the robot reproduces in its own frame: the "
                                "demonstrator's (imitation through its perspective) or its own "
                                "view of the demonstrator's side (an allocentric copy)")
    relation_kinds: tuple[str, ...] = param(("lateral", "between"),
                                            help="relations a key point must reproduce: lateral "
                                                 "(left of / right of), between (D5.2's), "
                                                 "depth (in front of / behind)")
    region_x_m: tuple[float, float] = param((0.25, 0.34), unit="m",
                                            help="the robot's side of the table, forward range "
                                                 "(cells whose grasp or carry posture the own "
                                                 "arm model does not solve are left out; "
                                                 "nearer than 25 cm the forearm sweeps over "
                                                 "objects and knocks them)")
    region_y_m: tuple[float, float] = param((-0.34, -0.02), unit="m",
                                            help="the robot's side of the table, left range "
                                                 "(cells at the sideways edge of what the own "
                                                 "arm model solves are left out)")
    grid_m: float = param(0.01, min=0.002, max=0.05, unit="m", help="placement search grid")
    palm_coverage_cut: bool = param(
        False, help="also leave out the cells outside the arm-head map's babbled palm coverage "
                    "(reach_margin_m). Off: the robot's estimate of an object is the "
                    "babbling-corrected stereo point and its own arm model solves the grasp, "
                    "neither needs a babbled posture nearby; the cut leaves out much of the "
                    "region the arm does reach)")
    reach_margin_m: float = param(-0.02, unit="m",
                                  help="with palm_coverage_cut: a cell is reachable when its "
                                       "palm coverage margin is above this")
    band_m: float = param(0.012, min=0.0, max=0.05, unit="m",
                          help="planned relations are kept this far from the relation margin")
    min_distance_m: float = param(0.085, min=0.03, max=0.3, unit="m",
                                  help="least distance between object centres in a plan when "
                                       "hand_clearance is off or no plan keeps the hand's "
                                       "keep-out (the open jaws, the approach)")
    hand_clearance: bool = param(True, help="plan with the hand's keep-out in the frame of each "
                                            "object's approach (the open jaws and palm beside "
                                            "it, the wrist's way in behind it) instead of "
                                            "min_distance_m all round")
    keep_out_m: tuple[float, ...] = param(
        (0.085, 0.05, 0.085, 0.165, 0.055), unit="m",
        help="the hand's keep-out for a neighbour's centre: beside the object (side), ahead "
             "of it, behind it (the open hand at the pre-grasp point, 5 cm behind, spans "
             "more than the object: its jaws reach neighbours behind and aside); then the "
             "trail behind it (length, side): the wrist's and the "
             "forearm's way in from the pre-grasp point. Where no plan keeps it, a trail half "
             "as long beyond `behind`, then none")
    keep_out_slack_m: tuple[float, float] = param(
        (0.01, 0.025), unit="m",
        help="(prior, most): the keep-out beside, ahead of and behind an object widened by the "
             "median of the robot's own placement misses (where it sees an object it put down "
             "against where it meant to; the prior until it has seen 3), at most `most`; plans "
             "try each trail with this slack first, then without")
    move_all: bool = param(True, help="when no one or two objects can be moved to make a key "
                                       "point hold, move every object (more picks)")
    park: bool = param(True, help="when moving every object cannot reach the key point one "
                                  "move per object (a row reversed on the robot's small side "
                                  "of the table), put one object aside first (one more pick)")
    early_touch_m: float = param(
        0.03, min=0.005, max=0.2, unit="m",
        help="a touch felt with the palm (own arm model) farther than this from the grasp "
             "point is not the object between the jaws: back out instead of closing (a touch "
             "that holds comes within a couple of cm of the object, one on a neighbour "
             "several cm short)")
    close_at_reach: bool = param(
        True, help="close the hand when the servo's approach ends with the palm (own arm model) "
                   "within early_touch_m of the grasp point though no touch was felt (the servo "
                   "can end right over a ball or block untouched, and would never close)")
    make_room: bool = param(
        True, help="when the hand's early touches blame a neighbour inside the object's "
                   "keep-out, move that neighbour to the nearest clear cell and plan again "
                   "(a neighbour standing there is what early touches mostly meet: the thumb or "
                   "fingers touch it on the way in)")
    corrections: int = param(2, min=0, max=5, help="re-plans after a failed visual check")
    pick_retries: int = param(2, min=0, max=5,
                              help="grasps tried again when the touch sensors say the object is "
                                   "not held (both jaws must press)")
    turn_taking: bool = param(True, help="wait for the partner's turn to end (eyes) each task")
    watch_period_s: float = param(0.1, min=0.02, max=0.5, unit="s",
                                  help="time between two frames while watching the partner")
    turn_confirm_s: float = param(0.4, min=0.0, max=2.0, unit="s",
                                  help="the partner's hand must be seen to stay at rest this "
                                       "long after its turn is seen to end (under noise the end "
                                       "can be seen a moment before the hand has stopped)")
    turn_timeout_s: float = param(6.0, min=0.5, max=60.0, unit="s",
                                  help="the robot acts anyway after watching this long")
    look_at_m: tuple[float, ...] = param((0.58, 0.0, 0.70), unit="m",
                                         help="where the robot looks while it watches its "
                                              "partner")
    carry_up_m: float = param(0.14, min=0.0, unit="m",
                              help="carry height above rest height: the carried object, the "
                                   "hanging jaws and the forearm clear a 6 cm cylinder on the "
                                   "way (lower, the forearm knocks standing cylinders over "
                                   "where the carry crosses them)")
    retract_m: float = param(0.03, min=0.0, unit="m", help="hand back-out after opening")
    absolute_tolerance_m: float = param(
        0.02, min=0.0, unit="m",
        help="scoring: an absolute step is reproduced when the demonstrated object's true "
             "displacement on the robot's side is this near the true demonstrated one (in the "
             "robot's frame) and no other object moved farther. Half the smallest object's "
             "width (4 cm): within it the object still covers most of its demonstrated "
             "footprint; the demonstrated hops are 6-16 cm")
    layout_x_m: tuple[float, float] = param(
        (0.25, 0.32), unit="m",
        help="the experimenter's set-up: where on the robot's side it puts the objects, forward "
             "range (within the arm's reach on baltazar: farther, the far corners are out of it)")
    layout_y_m: tuple[float, float] = param(
        (-0.34, -0.10), unit="m",
        help="the experimenter's set-up: where on the robot's side it puts the objects, left "
             "range (farther left the arm does not reach the far half of the side)")
    layout_spacing_m: float = param(
        0.09, min=0.03, max=0.3, unit="m",
        help="the experimenter's set-up: least distance between object centres (as the "
             "demonstrator's own layouts)")
    layout_band_m: float = param(
        0.015, min=0.0, max=0.05, unit="m",
        help="the experimenter's set-up: every stated relation this far from the relation "
             "margin (as the demonstrator's own layouts)")
    absolute_check_m: float = param(0.01, min=0.0, max=0.1, unit="m",
                                    help="the robot's own check of an absolute step: each moved "
                                         "object seen this near the demonstrated displacement "
                                         "(else the step is corrected like a relational one). "
                                         "Its description of the "
                                         "demonstrated move is itself up to about a centimetre "
                                         "off: a check as loose as the 2 cm an imitation is "
                                         "judged by accepts moves that fail it")
    settle_s: float = param(0.4, min=0.0, unit="s", help="time a placed object is left to settle")
    transport_speed: float = param(2.0, min=0.5, max=4.0,
                                   help="VITE gains of the transport moves (lift, carry, lower, "
                                        "retract, back to rest) over the grasp's: free-space "
                                        "moves need not creep")
