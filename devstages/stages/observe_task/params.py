"""Parameters of `observe_task` (what the experimenter lays out, what the robot is told)."""

from __future__ import annotations

from dataclasses import dataclass

from devstages.core.stage import param


@dataclass(frozen=True)
class ObserveTaskParams:
    demonstrations: int = param(5, min=1, max=1000, help="randomized demonstrations watched with the "
                                               "scene's own colours (described for imitate_task)")
    same_colour_demonstrations: int = param(
        3, min=0, max=1000, help="more demonstrations, watched and scored like the others, in which the "
                       "experimenter has painted two of the objects one colour: identities must "
                       "be tracked, not read off the colour (not handed on: the robot's own "
                       "objects are not painted)")
    moves: int = param(3, min=1, max=8, help="pick-and-place moves per demonstration (one of "
                                             "them changes no ordering)")
    objects: tuple[str, ...] = param((), help="scene objects the task uses (empty: every "
                                              "non-kinematic object)")
    frame_period_s: float = param(0.0875, min=0.01, max=0.5, unit="s",
                                  help="time between two stereo frames (0.0875: about D5.2's "
                                       "234 frames for three moves)")
    hold_s: float = param(0.8, min=0.0, max=5.0, unit="s",
                          help="how long the demonstrator holds still after each move")
    look_at_m: tuple[float, ...] = param((0.52, 0.08, 0.66), unit="m",
                                         help="where the head points and the eyes verge (the "
                                              "middle of the demonstrator's task area)")
    arm_rest_rad: tuple[float, ...] = param((0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
                                            help="the robot's arm while it watches (out of view)")
    area_x_m: tuple[float, ...] = param((0.40, 0.58), unit="m",
                                        help="task area along the robot's x (min, max)")
    area_y_m: tuple[float, ...] = param((-0.16, 0.32), unit="m",
                                        help="task area along the robot's y (min, max)")
    seat_turn_deg: tuple[float, ...] = param(
        (-30.0, 0.0), unit="deg",
        help="the demonstrator's seat is turned about the task area's middle by an angle drawn "
             "uniformly from this range (min, max) for each demonstration (0: across the table, "
             "negative: towards the robot's left); the robot is not told, it estimates the "
             "demonstrator's viewpoint. Beyond 0 its torso would stand behind the table's far "
             "edge, out of the table's cut, which is what the robot judges it by")
    margin_m: float = param(0.03, min=0.0, max=0.2, unit="m",
                            help="separation below which two objects are level (no relation)")
    relation_band_m: float = param(0.01, min=0.0, max=0.1, unit="m",
                                   help="true separations this close to the margin are not "
                                        "scored (no eye could judge them); layouts keep out "
                                        "of this band")
    near_margin_m: float = param(0.025, min=0.0, max=0.1, unit="m",
                                 help="each initial layout puts a pair's left-right separation "
                                      "within this of the margin (outside the band), and "
                                      "relations this near it are also scored apart "
                                      "(near_margin_accuracy)")
    confirm_frames: int = param(3, min=1, max=100,
                                help="quiet frames in a row that mark a task point")
    keyframe_tolerance_frames: int = param(3, min=0, max=30,
                                           help="a key frame this near a true task state counts")
    min_state_s: float = param(0.5, min=0.0, max=10.0, unit="s",
                               help="a true task state held at least this long must be found "
                                    "(shorter ones may be, uncounted)")
    head_reads: int = param(120, min=1, max=10000,
                            help="joint readings of the still head averaged (one per physics "
                                 "step) before the first demonstration; every frame adds one. "
                                 "Stereo depth is the vergence angle: one reading's encoder "
                                 "noise (0.01 rad) alone moves a point 0.6 m away by ~7 cm")
    max_demo_s: float = param(60.0, min=1.0, max=600.0, unit="s",
                              help="a demonstration longer than this is cut (a stuck script)")


def _check_range(key: str, values, n: int = 2) -> list[tuple[str, str]]:
    if len(values) != n:
        return [(key, f"expected {n} values, got {len(values)}: {list(values)}")]
    if n == 2 and values[0] >= values[1]:
        return [(key, f"min {values[0]} is not below max {values[1]}")]
    return []
