"""Parameters of the reaching study and the checks types and ranges cannot express."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.multimodal import CONTROLLERS
from devstages.core.stage import param


@dataclass(frozen=True)
class MovementSet:
    """Start and target postures drawn as fractions of each joint's range.

    A tuple with one value applies to every joint; otherwise one value per joint. Targets are the
    hand positions of the target postures, so every target is reachable; `near_limit_joints`
    random joints of the target posture are put within `near_limit_fraction` of a random limit.
    A start or target posture that puts a link of the robot inside another is drawn again.
    """

    name: str = param("centre", help="set name used in metric names")
    movements: int = param(20, min=1, max=500, help="movements (start/target pairs) per seed")
    start_low: tuple[float, ...] = param((0.3,), help="start posture: lowest fraction of range")
    start_high: tuple[float, ...] = param((0.7,), help="start posture: highest fraction of range")
    target_low: tuple[float, ...] = param((0.3,), help="target posture: lowest fraction of range")
    target_high: tuple[float, ...] = param((0.7,), help="target posture: highest fraction of range")
    near_limit_joints: int = param(0, min=0, max=100, help="target joints placed near a limit")
    near_limit_fraction: float = param(0.05, min=0.0, max=0.5,
                                       help="how near (fraction of range) those joints are")
    min_distance_m: float = param(0.06, min=0.0, unit="m", help="shortest hand movement accepted")
    max_distance_m: float = param(0.3, min=0.0, unit="m", help="longest hand movement accepted")


@dataclass(frozen=True)
class ReachingStudyParams:
    control_period_s: float = param(0.0125, min=0.001, max=0.1, unit="s",
                                    help="control step (rounded to whole physics steps)")
    settle_speed_m_s: float = param(0.001, min=1e-5, unit="m/s",
                                    help="a movement ends when the simulated hand has moved "
                                         "slower than this ...")
    settle_hold_s: float = param(0.25, min=0.0, unit="s", help="... for this long")
    max_steps: int = param(2400, min=10, max=20000,
                           help="cap on control steps per movement (reported when hit)")
    movement_seeds: int = param(3, min=1, max=20,
                                help="independent movement draws (from the stage's rng); "
                                     "claims are tested on all of them, paired")
    alpha: float = param(0.04, min=1e-4, max=1.0, help="VITE alpha per control step (Hersch 0.04)")
    beta: float = param(0.01, min=1e-4, max=1.0, help="VITE beta per control step; alpha=4beta")
    cartesian_influence: float = param(1.0, min=1e-4, max=1e4,
                                       help="kappa = W^x / (lever^2 W^theta) for multimodal/rest; "
                                            "max ratio A of eq. 5 for adaptive")
    rest_influence: float = param(0.001, min=0.0, max=1.0,
                                  help="rho of W^r = rho (d/d_ref)^2 lever^2 (rest controller)")
    rest_distance_scale_m: float = param(0.0, min=0.0, unit="m",
                                         help="d_ref of W^r (0: each movement's start distance)")
    rest_posture_fraction: tuple[float, ...] = param(
        (0.5,), help="rest posture theta_r as fractions of the joint ranges (workspace centre)")
    levers_m: tuple[float, ...] | None = param(
        None, unit="m", help="per-joint lever for W^theta (None: chain length beyond the joint)")
    go_ramp_steps: int = param(40, min=0, max=20000,
                               help="GO-signal ramp (control steps); 0 = no GO signal")
    go_compare_ramp_steps: int = param(
        0, min=0, max=20000, help="also run seed 0's movements with the GO setting toggled "
                                  "(this ramp when the study runs without GO); 0 = skip the "
                                  "comparison")
    tolerance_m: float = param(0.01, min=1e-4, unit="m",
                               help="reach tolerance: T of the dimensionless jerk is the time "
                                    "until the hand is first this close to the target")
    reach_error_mm: float = param(5.0, min=0.0, unit="mm",
                                  help="'reaches its target': final error at most this")
    reach_share: float = param(0.95, min=0.0, max=1.0,
                               help="... in at least this share of a set's movements")
    claim_alpha: float = param(0.05, min=1e-6, max=0.5,
                               help="one-sided sign-test level of every paired claim")
    bootstrap_resamples: int = param(2000, min=100, max=100000,
                                     help="resamples of every bootstrap interval")
    switch_jump_max: float = param(3.0, min=1.0, help="Figure 5: a continuous velocity changes "
                                   "at most this many times more at the switch than elsewhere")
    jerk_filter_samples: int = param(1, min=1, max=15,
                                     help="odd moving-average width on hand samples before jerk")
    limit_margin_rad: float = param(0.01, min=0.0, unit="rad",
                                    help="a joint closer than this to a limit is in contact")
    settle_s: float = param(0.3, min=0.0, unit="s", help="hold time at the start posture")
    table_clearance_m: float = param(
        0.06, min=0.0, unit="m", help="with a table in the scene: least height of the hand "
        "above it at the start, the target and along the straight line between them")
    body_clearance_m: float = param(
        0.005, min=0.0, max=0.05, unit="m", help="least distance between two links of the robot "
        "at every start and target posture (the experimenter's margin: the controllers know the "
        "joint limits, not the body)")
    movement_sets: tuple[MovementSet, ...] = param(
        (MovementSet(name="centre"),
         MovementSet(name="boundary", start_low=(0.35,), start_high=(0.65,), near_limit_joints=2,
                     near_limit_fraction=0.04)),
        help="movement sets; the study's claims use `centre_set` and `boundary_set`")
    centre_set: str = param("centre", help="name of the set in the workspace centre")
    boundary_set: str = param("boundary", help="name of the set near the workspace boundary")
    grid_cartesian_influence: tuple[float, ...] = param(
        (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0),
        help="Figure 4 abscissa: Cartesian influences kappa (and adaptive amplitudes A)")
    grid_rest_influence: tuple[float, ...] = param(
        (0.0, 0.0003, 0.001), help="Figure 4 lines: rest influences rho (0 = multimodal)")
    grid_movements: int = param(3, min=0, max=500,
                                help="boundary movements per seed in every Figure-4 "
                                     "cell (0: skip the grid)")
    switch_trials: int = param(3, min=0, max=500,
                               help="Figure 5: target-switch movements (0: skip)")
    switch_step: int = param(60, min=1, max=20000, help="control step of the target switch")
    switch_controller: str = param("adaptive", choices=CONTROLLERS,
                                   help="controller used for the switch movements")
    plots: bool = param(True, help="draw Figures 2-5 and the summary (a smoke run may skip them)")


def check_params(params: ReachingStudyParams, robot) -> list[tuple[str, str]]:
    names = [s.name for s in params.movement_sets]
    problems = [(key, f"no movement set named '{getattr(params, key)}' (sets: "
                 f"{', '.join(names)})") for key in ("centre_set", "boundary_set")
                if getattr(params, key) not in names]
    if len(set(names)) != len(names):
        problems.append(("movement_sets", "set names must be unique"))
    arm = getattr(robot, "groups", {}).get("arm") if robot is not None else None
    if arm is None:
        problems.append(("movement_sets", f"the reaching study needs an 'arm' joint group; "
                         f"robot {getattr(robot, 'name', '?')!r} has "
                         f"{sorted(getattr(robot, 'groups', {}))}"))
        return problems
    problems += _per_joint_problems(params, arm)
    problems += _study_problems(params)
    return problems


def _per_joint(problems: list, arm, field: str, what: str, values, *, positive: bool = False):
    """`values` broadcast to the arm's joints, or None after recording the problem."""
    n, joints = len(arm.joints), ", ".join(arm.joints)
    arr = np.asarray(values, dtype=float).ravel()
    if arr.size not in (1, n):
        problems.append((field, f"{what}: give 1 value or {n} (one per arm joint: "
                         f"{joints}), got {arr.size}"))
        return None
    bad = arr <= 0.0 if positive else (arr < 0.0) | (arr > 1.0)
    if np.any(bad) or not np.all(np.isfinite(arr)):
        problems.append((field, f"{what}: every value must be "
                         f"{'> 0' if positive else 'a fraction in [0, 1]'}, got "
                         f"{[float(v) for v in arr]}"))
        return None
    return np.broadcast_to(arr, (n,))


def _per_joint_problems(params: ReachingStudyParams, arm) -> list[tuple[str, str]]:
    """The values given per arm joint: levers, rest posture, the movement sets' boxes."""
    problems: list[tuple[str, str]] = []
    if params.levers_m is not None:
        _per_joint(problems, arm, "levers_m", "levers_m", params.levers_m, positive=True)
    _per_joint(problems, arm, "rest_posture_fraction", "rest_posture_fraction",
               params.rest_posture_fraction)
    for mset in params.movement_sets:
        for lo_name, hi_name in (("start_low", "start_high"), ("target_low", "target_high")):
            lo, hi = (_per_joint(problems, arm, "movement_sets", f"set '{mset.name}' {name}",
                                 getattr(mset, name)) for name in (lo_name, hi_name))
            if lo is not None and hi is not None and np.any(lo > hi):
                bad = [arm.joints[j] for j in np.nonzero(lo > hi)[0]]
                problems.append(("movement_sets", f"set '{mset.name}': {lo_name} > {hi_name}"
                                 f" for {', '.join(bad)}"))
        if mset.min_distance_m > mset.max_distance_m:
            problems.append(("movement_sets", f"set '{mset.name}': min_distance_m "
                             f"{mset.min_distance_m:g} > max_distance_m "
                             f"{mset.max_distance_m:g}"))
    return problems


def _study_problems(params: ReachingStudyParams) -> list[tuple[str, str]]:
    """The target switch, the jerk filter and the Figure-4 grid."""
    problems: list[tuple[str, str]] = []
    if params.switch_trials > 0 and params.switch_step >= params.max_steps:
        problems.append(("switch_step", f"the target switch must happen inside the movement:"
                         f" switch_step {params.switch_step} >= max_steps {params.max_steps}"))
    if params.jerk_filter_samples % 2 == 0:
        problems.append(("jerk_filter_samples", "use an odd width (a centred filter without "
                         f"delay), got {params.jerk_filter_samples}"))
    if params.grid_movements > 0:
        kappas, rhos = params.grid_cartesian_influence, params.grid_rest_influence
        if not kappas or min(kappas) <= 0.0:
            problems.append(("grid_cartesian_influence", "give at least one influence, "
                             "every one > 0"))
        elif list(kappas) != sorted(set(kappas)):
            problems.append(("grid_cartesian_influence", "give distinct influences in "
                             "increasing order (an interior minimum is read along it)"))
        if not rhos or min(rhos) < 0.0:
            problems.append(("grid_rest_influence", "give at least one influence, "
                             "every one >= 0"))
        elif len(set(rhos)) != len(rhos):
            problems.append(("grid_rest_influence", "give distinct influences"))
    return problems
