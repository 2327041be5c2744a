"""Before mapping, the robot looks at its own hand at a few postures spread over its arm-head
map and learns the offsets of its head joint readings (`perception.head_calibration`).

Everything from pixels, read joints and the robot's own kinematics: the arm goes to a babbled
posture (commanded, so its angles are known), the gaze controller foveates the magenta hand
marker, and the pair (filtered head joints at fixation, marker position by the own arm chain)
is one calibration sample.
"""

from __future__ import annotations

import numpy as np

from devstages.control.gaze import GazeGains, solve_eyes, solve_neck
from devstages.control.gaze_loop import Fixator
from devstages.perception.head_calibration import HeadCalibration
from devstages.perception.reachability import chain_positions


def spread_indices(points: np.ndarray, n: int) -> list[int]:
    """Farthest-point sample of n rows (standardised), starting from the most central one."""
    pts = np.asarray(points, float)
    if len(pts) <= n:
        return list(range(len(pts)))
    z = (pts - pts.mean(axis=0)) / np.maximum(pts.std(axis=0), 1e-12)
    chosen = [int(np.argmin(np.linalg.norm(z, axis=1)))]
    dist = np.linalg.norm(z - z[chosen[0]], axis=1)
    while len(chosen) < n:
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(z - z[nxt], axis=1))
    return chosen


def _move_arm(world, q, timeout_s: float = 3.0, tol_rad: float = 0.01) -> None:
    world.command_joints("arm", q)
    for _ in range(int(timeout_s / world.dt_s / 8)):
        world.step(8)
        if np.max(np.abs(world.read_joints("arm") - q)) < tol_rad + 3 * \
                world.scene.encoder_noise_rad:
            break
    world.step(int(round(0.1 / world.dt_s)))


def look_at_own_hand(ctx, head, arm_head_map, params) -> tuple[HeadCalibration, int]:
    """Fit the head calibration from `params.calibration_looks` looks; returns it and the stereo
    pairs rendered. Call with the arm above the table (at home): the babbled postures are
    there, and from the hanging rest posture the table is in the way."""
    from devstages.palette import COLOURS, HAND_MARKER_COLOUR

    world = ctx.world
    n_neck, n_eyes = len(world.groups["head"].joint_names), len(world.groups["eyes"].joint_names)
    if params.calibration_looks <= 0 or arm_head_map.samples == 0 or "arm" not in world.groups:
        return HeadCalibration.identity(n_neck, n_eyes), 0
    fx = Fixator(world, COLOURS[HAND_MARKER_COLOUR], params.control_period_s,
                 GazeGains(neck_gain=0.3))
    postures = arm_head_map.synergy.posture(arm_head_map.arm_latents)
    marker = world.chain("hand_marker")
    arm_names = tuple(world.groups["arm"].joint_names)
    necks, eyes, targets = [], [], []
    for i in spread_indices(arm_head_map.head_coords, params.calibration_looks):
        q = np.asarray(postures[i], float)
        full = np.asarray(world.commanded_joints("arm"), float).copy()
        for j, name in enumerate(arm_head_map.synergy.joint_names):
            full[arm_names.index(name)] = q[j]
        _move_arm(world, full)
        # look where the map says the hand is (as babbling did), then foveate it
        expected = arm_head_map.frame.point(arm_head_map.head_coords[i])
        q_neck = solve_neck(fx.head, expected, world.commanded_joints("head"))
        world.command_joints("head", q_neck)
        world.command_joints("eyes", solve_eyes(fx.head, expected, q_neck, fx.head.eyes_rest_rad))
        world.step(int(round(0.4 / world.dt_s)))
        fx.reset()
        centred = 0
        for _ in range(params.max_fixation_steps * 2):
            obs = fx.step()
            centred = centred + 1 if obs.detected_error_px(fx.head) <= \
                params.fixation_tolerance_px else 0
            if centred >= params.hold_steps:
                break
        ok = centred >= params.hold_steps
        if ok:
            reads = []
            for _ in range(8):  # hold still: the filter averages the encoder noise
                world.step(2)
                reads.append(fx.head_joints())
            qn, qe = (np.mean([r[k] for r in reads], axis=0) for k in (0, 1))
            target = chain_positions(marker, full[None], arm_names)[0]
            necks.append(qn)
            eyes.append(qe)
            targets.append(target)
        ctx.log("calibration_look", {"posture": int(i), "fixated": bool(ok),
                                     "arm_rad": full.tolist()})
    if not targets:
        return HeadCalibration.identity(n_neck, n_eyes), fx.images_rendered
    calibration = HeadCalibration.fit(head, necks, eyes, targets)
    ctx.log("calibration", {"neck_offset_rad": calibration.neck_offset_rad.tolist(),
                            "eyes_offset_rad": calibration.eyes_offset_rad.tolist(),
                            "residual_m": calibration.residual_m,
                            "residual_before_m": calibration.residual_before_m,
                            "samples": calibration.samples})
    return calibration, fx.images_rendered
