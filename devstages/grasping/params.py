"""Parameters of the grasping skill (the workbench, the visual servo) and the checks they share:
the stages that reach and grasp (`reach`, `visual_grasp`, `imitate_task`) build theirs on these."""

from __future__ import annotations

from dataclasses import dataclass

from devstages.control.broyden import LAWS
from devstages.core.stage import param


@dataclass(frozen=True)
class GraspBenchParams:
    """The workbench's parameters (placements, the open-loop reach, the reflex grasp, scoring)."""

    trials: int = param(20, min=1, max=10000,
                        help="randomized placements (each perceived by the robot)")
    objects: tuple[str, ...] = param((), help="scene objects to place (default: every dynamic "
                                               "object of the scene)")
    region_x_m: tuple[float, float] = param((0.24, 0.34), unit="m",
                                            help="placement range, forward of the torso")
    region_y_m: tuple[float, float] = param((-0.28, -0.10), unit="m",
                                            help="placement range, left of the torso (the right "
                                                 "arm reaches the right half of the table)")
    use_near_space_map: bool = param(True, help="also reach for each reachable object of the "
                                                "near_space_map product, if there is one")
    success_tolerance_m: float = param(0.02, min=0.0, unit="m",
                                       help="palm centre to object for a reach to count: the "
                                            "open jaws leave 1.5-2 cm either side of a 4-5 cm "
                                            "object (8 cm gap)")
    approach_down_rad: float = param(0.6, min=0.0, max=1.5, unit="rad",
                                     help="grasp orientation: hand axis below the horizontal")
    held_abduction_rad: float = param(0.3, unit="rad",
                                      help="shoulder abduction held while grasping (elbow out)")
    pregrasp_distance_m: float = param(0.06, min=0.0, unit="m",
                                       help="pre-grasp point back along the hand axis")
    map_query_up_m: float = param(0.04, unit="m",
                                  help="the arm-head map is asked for the marker this far above "
                                       "the object (inside the babbled region: the marker rides "
                                       "above the palm); the robot's own arm model then carries "
                                       "the target back down")
    self_calibration: bool = param(True, help="correct the head model's 3-D estimate of the "
                                   "object with the fixation correction fitted to the arm-head "
                                   "map's babbled pairs (as near_space_map does): the visual "
                                   "servo's targets are placed around it")
    grasp_height_m: float = param(0.01, unit="m",
                                  help="the palm centre aims this far above the object's centre "
                                       "(the tilted jaws' tips clear the table)")
    arm_rest_rad: tuple[float, ...] = param(
        (0.3, 0.9, 0.5, 2.0, 0.0, 0.0), unit="rad",
        help="arm posture while the eyes look for the object: raised to the right, out of the "
             "view and above the table (a hanging arm would catch the table edge from below)")
    via_height_m: float = param(0.06, min=0.0, unit="m",
                                help="the reach first goes this far above the pre-grasp point, "
                                     "so the forearm does not drag over the table edge")
    push_through_m: float = param(0.03, min=0.0, unit="m",
                                  help="the approach aims this far beyond the target, so the "
                                       "palm meets an object that is a little further")
    touch_threshold_n: float = param(0.1, min=0.0, unit="N",
                                     help="touch force that triggers the reflex (a 50 g ball "
                                          "rolls away from a jaw that pushes it with less than "
                                          "0.5 N)")
    lift_m: float = param(0.08, min=0.0, unit="m", help="lift after closing")
    hold_s: float = param(1.0, min=0.0, unit="s", help="time the object must stay up")
    success_rise_m: float = param(0.05, min=0.0, unit="m", help="rise that counts as lifted")
    vite_alpha: float = param(0.3, min=0.001, max=1.0,
                              help="VITE alpha per control step (alpha = 4 beta: critically "
                                   "damped, about 45 steps to settle)")
    vite_beta: float = param(0.075, min=0.001, max=1.0, help="VITE beta per control step")
    cartesian_influence: float = param(1.0, min=0.0, help="multimodal kappa")
    reach_control_period_s: float = param(0.02, min=0.004, unit="s",
                                          help="VITE control period")
    max_reach_steps: int = param(120, min=10, max=100000, help="VITE steps per movement (cap)")
    gaze_control_period_s: float = param(0.04, min=0.005, unit="s",
                                         help="time between eye images while foveating")
    fixation_tolerance_px: float = param(0.5, min=0.0, unit="px",
                                         help="centroid error that ends a foveation")
    max_fixation_steps: int = param(60, min=2, max=100000, help="gaze steps to find and foveate")


@dataclass(frozen=True)
class ServoParams(GraspBenchParams):
    """The workbench's parameters plus the visual servo's (Broyden alignment, approach, restarts)."""

    law: str = param("exponential", choices=LAWS, help="convergence profile g of the control law")
    gain: float = param(0.6, min=0.01, max=1.0, help="exponential law: fraction of J^+ e per step")
    linear_speed_rad: float = param(0.05, min=0.001, unit="rad",
                                    help="linear law: step length in joint space")
    max_step_rad: float = param(0.15, min=0.001, unit="rad", help="cap on one servo step")
    broyden_alpha: float = param(0.5, min=0.0, max=1.0, help="Broyden update rate")
    min_update_rad: float = param(0.004, min=0.0, unit="rad",
                                  help="moves shorter than this do not update J (pixel noise "
                                       "would dominate dy)")
    initial_jacobian: str = param("explore", choices=("explore", "model"),
                                  help="without a stored Jacobian nearby: three exploratory "
                                       "moves, or the robot's own kinematic and camera model")
    explore_step_rad: float = param(0.04, min=0.001, unit="rad", help="exploratory move size")
    memory_radius: float = param(0.12, min=0.0, unit="rad",
                                 help="a stored Jacobian is reused within this distance in head "
                                      "fixation coordinates (0: never reuse)")
    align_tolerance_px: float = param(1.5, min=0.0, unit="px",
                                      help="largest coordinate error that counts as aligned at "
                                           "the pre-grasp point")
    max_servo_steps: int = param(20, min=1, max=100000, help="servo steps to align (cap)")
    approach_step_m: float = param(0.012, min=0.001, unit="m",
                                   help="how far the servo target slides forward per step")
    max_approach_steps: int = param(14, min=1, max=100000, help="servo steps of the approach (cap)")
    blocked_rad: float = param(0.03, min=0.0, unit="rad",
                               help="an approach move that stops this far from its command, "
                                    "twice in a row, is felt as contact (proprioception) and "
                                    "triggers the reflex like touch")
    max_store_condition: float = param(200.0, min=1.0,
                                       help="a refined Jacobian more ill-conditioned than this is "
                                            "not kept in the image_jacobian memory")
    move_timeout_s: float = param(0.4, min=0.02, unit="s", help="time allowed for a servo move")
    grasp_attempts: int = param(3, min=1, max=100,
                                help="grasps per placement: after one the hand feels fail (no "
                                     "touch, or the jaws hold nothing after the lift) the robot "
                                     "withdraws, finds the object again and restarts; the "
                                     "open-loop baseline gets as many")


def object_problems(scene, names) -> list[tuple[str, str]]:
    dynamic = [o.name for o in scene.objects if not o.kinematic]
    if not names and not dynamic:
        return [("objects", "the scene has no dynamic (graspable) object")]
    return [("objects", f"the scene has no object '{n}'") for n in names
            if n not in {o.name for o in scene.objects}]


def bench_problems(params: GraspBenchParams, scene, robot) -> list[tuple[str, str]]:
    """What a scene and robot must offer the workbench: the objects to place, an arm and a hand,
    ordered region bounds."""
    problems = object_problems(scene, params.objects)
    if "arm" not in robot.groups or "hand" not in robot.groups:
        problems.append(("objects", f"robot '{robot.name}' needs joint groups 'arm' and "
                                    "'hand'"))
    for key in ("region_x_m", "region_y_m"):
        lo, hi = getattr(params, key)
        if lo > hi:
            problems.append((key, f"lower {lo} is greater than upper {hi}"))
    return problems
