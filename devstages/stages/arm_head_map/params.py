"""Parameters of stage `arm_head_map`, their checks, and the synergy they describe.

The default synergy is baltazar's (robots differ only here, in configuration): three latent axes
fitted (least squares of the hand position over a latent grid, penalising table and torso
clearance, on capsule approximations of the links) so that babbling sweeps the hand, palm level
and jaws horizontal, over the near table top: hand centre x 0.15-0.34 m, y -0.33 - -0.01 m,
z 0.657-0.81 m (from a resting 4-5 cm object's centre height to 18 cm above the table); hand
marker x 0.13-0.30, y -0.32 - -0.06, z 0.68-0.84. Links stay >= 6 mm above the table.

The default test region is the marker box inside that zone (a region of space, not the
synergy's distribution): x 0.14-0.29, y -0.31 - -0.06, z 0.69-0.82 m. Points the true arm can
reach outside the synergy's zone are outside the map: `coverage_margin` says so, and
`coverage_rate` reports how many test targets are inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.config.errors import did_you_mean
from devstages.core.stage import param
from devstages.learning.synergy import ArmSynergy, PalmHold
from devstages.config.scene_checks import held_target_problems


@dataclass(frozen=True)
class SynergyAxis:
    """One latent axis of the arm synergy: the joint change from the centre posture at z = +1."""

    name: str = param("axis", help="what moving along this axis does (for plots and logs)")
    delta_rad: tuple[float, ...] = param((0.0,), unit="rad",
                                         help="change of each arm joint at z = +1 (z = -1: "
                                              "the opposite change); one value per arm joint")


DEFAULT_AXES = (
    SynergyAxis(name="forward", delta_rad=(0.373, -0.118, -0.204, -0.45, 0.0, 0.0)),
    SynergyAxis(name="inward", delta_rad=(0.371, -0.245, -0.685, 0.097, 0.0, 0.0)),
    SynergyAxis(name="up", delta_rad=(0.183, 0.038, 0.056, 0.125, 0.0, 0.0)),
)


@dataclass(frozen=True)
class ArmHeadMapParams:
    babbling: str = param("motor", choices=("motor", "goal"),
                          help="random motor babbling, or goal babbling with the current map")
    samples: int = param(300, min=1, max=100000,
                         help="babbling samples per attempt (a retry adds more)")
    compare_babbling: bool = param(False, help="also babble a second map in the other mode, "
                                               "for the learning-curve comparison (doubles "
                                               "the babbling time; the product is unaffected)")
    curve_samples: tuple[float, ...] = param(
        (10, 25, 50, 100, 150, 200, 300, 400, 600, 800), unit="samples",
        help="sample counts at which the learning curve is evaluated")
    test_targets: int = param(25, min=1, max=10000, help="held-out targets for reach_error_cm")
    test_postures: int = param(25, min=1, max=10000, help="held-out arm postures for look_error_px")
    test_region_lower_m: tuple[float, ...] = param(
        (0.14, -0.31, 0.69), unit="m",
        help="corner of the box reach targets (hand-marker positions) are drawn from, "
             "uniformly and independently of the synergy; the experimenter keeps those the "
             "true arm can reach with the synergy's palm orientation")
    test_region_upper_m: tuple[float, ...] = param((0.29, -0.06, 0.82), unit="m",
                                                   help="opposite corner of that box")
    test_clearance_m: float = param(0.03, min=0.0, unit="m",
                                    help="height every arm joint keeps above the table top in "
                                         "the experimenter's reachability check")
    target: str = param("target", help="scene object the experimenter shows as a reach target")
    synergy_centre_rad: tuple[float, ...] = param(
        (0.644, 0.64, -0.659, 1.612, 0.4, -0.4), unit="rad",
        help="arm posture at z = 0 (the palm-hold joints' values only start their solve)")
    synergy_axes: tuple[SynergyAxis, ...] = param(
        DEFAULT_AXES, help="the three latent axes: joint changes from the centre at z = +1")
    palm_hold_joints: tuple[str, ...] = param(
        ("wrist_rotation", "wrist_flexion"),
        help="two arm joints solved (robot's own kinematics) to hold the palm orientation; "
             "empty: no hold (the synergy is purely linear)")
    palm_tip: str = param("hand", help="robot.yaml tip whose frame is the palm")
    palm_approach_axis: tuple[float, ...] = param(
        (0.0, 0.0, -1.0), help="palm-frame axis pointing where the hand approaches (fingers)")
    palm_approach_elevation_rad: float = param(
        0.0, min=-1.5, max=1.5, unit="rad",
        help="held elevation of the approach axis (0: horizontal, negative: pointing down)")
    palm_level_axis: tuple[float, ...] = param(
        (0.0, 1.0, 0.0), help="palm-frame axis held horizontal (the axis the jaws close along)")
    neighbours: int = param(16, min=2, max=1000, help="k of the locally weighted regression")
    robust_regression: bool = param(True, help="down-weight samples that disagree with their "
                                               "neighbours (a wrong fixation) in each local fit")
    goal_exploration: float = param(0.15, min=0.0, max=1.0,
                                    help="std of the exploration noise of goal babbling "
                                         "(synergy units, range [-1, 1])")
    goal_bootstrap: int = param(20, min=1, max=100000,
                                help="motor-babbling samples before goal babbling")
    control_period_s: float = param(0.04, min=0.005, max=0.5, unit="s",
                                    help="time between two eye images / gaze commands")
    neck_gain: float = param(0.3, min=0.0, max=1.0,
                             help="fraction of the neck's pointing error removed per step")
    settle_tolerance_px: float = param(
        4.0, min=0.0, unit="px",
        help="both blob centroids this near their image centres: the hand is found and its "
             "point is measured (triangulated), with the head held still")
    joint_sem_rad: float = param(0.001, min=0.0, unit="rad",
                                 help="encoder reads (one per physics step, at least 3) are "
                                      "averaged until their mean's standard error is below "
                                      "this, or their count reaches the limit below")
    joint_reads: int = param(24, min=1, max=10000, help="most encoder reads per babbled hand point")
    test_joint_reads: int = param(64, min=1, max=10000,
                                  help="most encoder reads per held-out target point "
                                       "(its error is not averaged by the "
                                       "regression, so it may take more)")
    centroid_sem_px: float = param(0.15, min=0.01, unit="px",
                                   help="images per measurement: enough for this standard "
                                        "error of the centroids, given their learned scatter")
    max_measure_frames: int = param(6, min=1, max=1000, help="most images averaged per measurement")
    noise_probe_dof: int = param(10, min=1, max=1000,
                                 help="centroid-scatter degrees of freedom gathered "
                                      "(3 images per measurement) before the "
                                      "image count is chosen from it")
    test_fixation_frames: int = param(3, min=1, max=1000,
                                      help="least images per held-out target measurement")
    max_fixation_steps: int = param(40, min=2, max=100000, help="control steps to find and foveate")
    give_up_steps: int = param(8, min=1, max=100000,
                               help="with the head pointed by the map, control steps "
                                    "after which a hand not yet seen by both eyes "
                                    "is given up (its marker is occluded)")
    move_timeout_s: float = param(3.0, min=0.1, unit="s", help="time allowed for a movement")
    arrive_tolerance_rad: float = param(
        0.03, min=0.0, unit="rad",
        help="a movement has arrived when every joint reads within this of its command and "
             "moves slower than settle_speed_rad_s (or reads within the fine tolerance)")
    settle_speed_rad_s: float = param(0.05, min=0.0, unit="rad/s",
                                      help="joint speed below which a movement has settled")
    arm_rest_rad: tuple[float, ...] = param(
        (0.0, 0.15, 0.0, 0.0, 0.0, 0.0), unit="rad",
        help="arm posture while a reach target is shown (out of the way)")


def param_problems(params: ArmHeadMapParams, scene, robot) -> list[tuple[str, str]]:
    """Problems as (key, message), for `check_params`."""
    p = params
    problems = held_target_problems(scene, p.target)
    if "arm" not in robot.groups:
        return problems + [("synergy_axes", f"robot '{robot.name}' has no joint group 'arm' "
                            f"(groups: {', '.join(sorted(robot.groups))})")]
    arm = robot.groups["arm"].joints
    n, joints = len(arm), ", ".join(arm)
    for name in p.palm_hold_joints:
        if name not in arm:
            problems.append(("palm_hold_joints", f"the arm has no joint '{name}'"
                             + did_you_mean(name, arm)))
    if p.palm_hold_joints and (len(p.palm_hold_joints) != 2
                               or len(set(p.palm_hold_joints)) != 2):
        problems.append(("palm_hold_joints", "expected two different arm joints (they hold "
                         f"two palm angles) or none, got {list(p.palm_hold_joints)}"))
    if p.palm_hold_joints and p.palm_tip not in getattr(robot, "tips", {p.palm_tip: None}):
        problems.append(("palm_tip", f"robot '{robot.name}' has no tip '{p.palm_tip}'"
                         + did_you_mean(p.palm_tip, list(robot.tips))))
    for key in ("palm_approach_axis", "palm_level_axis"):
        v = np.asarray(getattr(p, key), float)
        if v.shape != (3,) or np.linalg.norm(v) < 1e-9:
            problems.append((key, f"expected a non-zero 3-vector, got {list(getattr(p, key))}"))
    if len(p.synergy_axes) != 3:
        problems.append(("synergy_axes", f"expected 3 axes (the synergy is 3-D), got "
                         f"{len(p.synergy_axes)}"))
    for i, axis in enumerate(p.synergy_axes):
        if len(axis.delta_rad) != n:
            problems.append((f"synergy_axes[{i}].delta_rad", f"expected {n} values (one per "
                             f"arm joint: {joints}), got {len(axis.delta_rad)}"))
    if len(p.synergy_axes) == 3 and all(len(a.delta_rad) == n for a in p.synergy_axes):
        matrix = np.array([a.delta_rad for a in p.synergy_axes]).T
        held = [arm.index(j) for j in p.palm_hold_joints if j in arm]
        rows = [i for i in range(n) if i not in held]
        if np.linalg.matrix_rank(matrix[rows]) < 3:
            problems.append(("synergy_axes", "the three axes must be independent over the "
                             "joints the palm hold does not set"))
    for key in ("synergy_centre_rad", "arm_rest_rad"):
        values = getattr(p, key)
        if len(values) != n:
            problems.append((key, f"expected {n} values (one per arm joint: {joints}), "
                             f"got {len(values)}"))
    for key in ("test_region_lower_m", "test_region_upper_m"):
        if len(getattr(p, key)) != 3:
            problems.append((key, f"expected (x, y, z), got {list(getattr(p, key))}"))
    if len(p.test_region_lower_m) == len(p.test_region_upper_m) == 3 and any(
            lo >= hi for lo, hi in zip(p.test_region_lower_m, p.test_region_upper_m)):
        problems.append(("test_region_lower_m", "every lower corner value must be below "
                         "test_region_upper_m's"))
    if any(c < 1 for c in p.curve_samples):
        problems.append(("curve_samples", "sample counts must be >= 1, got "
                         f"{list(p.curve_samples)}"))
    return problems


def build_synergy(params: ArmHeadMapParams, world) -> ArmSynergy:
    """The synergy of the parameters on the world's arm group and the robot's own chains."""
    group = world.groups["arm"]
    names = tuple(group.joint_names)
    centre = np.array(params.synergy_centre_rad, float)
    matrix = np.array([a.delta_rad for a in params.synergy_axes], float).T
    lower = np.asarray(group.lower_rad, float)
    upper = np.asarray(group.upper_rad, float)
    hold = None
    if params.palm_hold_joints:
        chain = world.chain(params.palm_tip)
        hold = PalmHold(tuple(names.index(j) for j in params.palm_hold_joints), chain,
                        tuple(names.index(j) for j in chain.joint_names),
                        _unit(params.palm_approach_axis),
                        float(params.palm_approach_elevation_rad),
                        _unit(params.palm_level_axis))
    return ArmSynergy(names, centre, matrix, lower, upper, hold)


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, float)
    return tuple(float(x) for x in v / np.linalg.norm(v))
