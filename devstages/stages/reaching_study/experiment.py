"""Executing and scoring one movement in pybullet: the measurement protocol of the study.

Protocol (stated because the jerk integral depends on it, FACTS.md):
- the arm is put at the start posture and held there `settle_s`; the last three control periods
  of that hold are recorded (true rest samples: the onset's jerk is measured, never padded);
- the controller runs on its internal joint state, as Hersch's did, and its joint command goes
  to the arm's speed-limited position servos every control period;
- the movement ends when the *simulated* hand has moved slower than `settle_speed_m_s` for
  `settle_hold_s` (after the GO ramp), or at the cap `max_steps`, which is reported;
- every figure is computed from the samples taken (no padding at either end): hand ISJ, joint
  ISJ, the dimensionless jerk ISJ * T^5 / D^2 (T: time until the hand is first within
  `tolerance_m` of the target, the whole movement if never; D: start-to-target distance; 720 for
  a minimum-jerk movement), the same for the joints (D: joint-space distance from the start to
  the final posture), the path ratio (hand path / start-to-target distance), the final
  error, limit contacts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from devstages.control.multimodal import MultimodalReacher
from devstages.metrics.smoothness import integral_squared_jerk, path_length_m

PRE_SAMPLES = 3  # recorded rest samples before onset: one full third difference of rest


@dataclass
class Trace:
    """One executed movement, sampled every control step (row 0 = onset)."""

    hand_m: np.ndarray       # (N+1, 3) simulated hand
    q_meas: np.ndarray       # (N+1, n) true joints
    qd_meas: np.ndarray      # (N+1, n) backward-difference joint velocity
    targets_m: np.ndarray    # (N+1, 3) target in force at each step
    dt_s: float
    pre_hand_m: np.ndarray   # (PRE_SAMPLES, 3) the hand at rest just before onset (measured)
    pre_q_meas: np.ndarray   # (PRE_SAMPLES, n)
    capped: bool = False     # stopped by max_steps, not by settling


@dataclass
class MovementScore:
    isj: float               # hand, m^2/s^5
    dimensionless_jerk: float  # ISJ * T^5 / D^2 (720: minimum jerk)
    joint_isj: float         # sum over joints, rad^2/s^5
    joint_dimensionless_jerk: float  # joint_isj * T^5 / |q_end - q_start|^2
    path_ratio: float        # hand path / |target - start|
    final_error_mm: float
    reach_time_s: float      # first within tolerance (nan: never)
    duration_s: float        # onset to settled (or cap)
    capped: float            # 1: hit the cap
    limit_contacts: float    # entries into a joint-limit band
    distance_m: float        # |target - start|


def fractions(values: tuple[float, ...], n: int, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size == 1:
        return np.full(n, float(arr[0]))
    if arr.size != n:
        raise ValueError(f"{what}: give 1 or {n} values, got {arr.size}")
    return arr


class Movement(NamedTuple):
    """One movement the experimenter asks for."""

    start_rad: np.ndarray            # the arm's start posture (set up at rest)
    target_m: np.ndarray             # the target: the hand position of ...
    target_posture_rad: np.ndarray   # ... this posture (the experimenter's, never a controller's)


def draw_movements(chain, mset, rng, clears=lambda a, b: True,
                   body_allows=lambda q: True) -> list[Movement]:
    """The movements of one set, drawn from `rng`.

    A movement counts only when both postures are ones the body can take (`body_allows`: no
    link inside another) and it clears the scene (`clears`); the draws from `rng` are the same
    whichever movements are refused."""
    lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
    n, span = lower.size, upper - lower
    lo_s, hi_s = (fractions(v, n, mset.name) for v in (mset.start_low, mset.start_high))
    lo_t, hi_t = (fractions(v, n, mset.name) for v in (mset.target_low, mset.target_high))
    out: list[Movement] = []
    for _ in range(200 * mset.movements):
        q0 = lower + rng.uniform(lo_s, hi_s) * span
        qt = lower + rng.uniform(lo_t, hi_t) * span
        for j in rng.choice(n, size=min(mset.near_limit_joints, n), replace=False):
            depth = rng.uniform(0.0, mset.near_limit_fraction) * span[j]
            qt[j] = lower[j] + depth if rng.random() < 0.5 else upper[j] - depth
        start, target = chain.position(q0), chain.position(qt)
        d = np.linalg.norm(target - start)
        if (mset.min_distance_m <= d <= mset.max_distance_m and clears(start, target)
                and body_allows(q0) and body_allows(qt)):
            out.append(Movement(q0, target, qt))
            if len(out) == mset.movements:
                return out
    raise ValueError(f"movement set {mset.name!r}: could not draw {mset.movements} movements "
                     f"with hand distance in [{mset.min_distance_m}, {mset.max_distance_m}] m and "
                     f"both postures clear of the robot's own links")


def free_of_self_contact(world, clearance_m: float, group: str = "arm"):
    """The experimenter's test of a posture: no link of the robot within `clearance_m` of
    another (it knows the body's geometry as it knows the table's). A movement to a posture the
    body cannot take would measure the collision, not the controller."""
    return lambda q: world.experimenter.self_clearance_m(group, q) >= clearance_m


def draw_sets(world, chain, params, draw_seeds, clears=lambda a, b: True
              ) -> tuple[dict[str, list[Movement]], dict[str, list[int]]]:
    """Every set's movements for each draw seed (a generator per seed, the sets in order), and
    the index of the draw each movement came from."""
    body_allows = free_of_self_contact(world, params.body_clearance_m)
    sets: dict[str, list[Movement]] = {s.name: [] for s in params.movement_sets}
    seed_of: dict[str, list[int]] = {s.name: [] for s in params.movement_sets}
    for k, seed in enumerate(draw_seeds):
        rng = np.random.default_rng(int(seed))
        for mset in params.movement_sets:
            moves = draw_movements(chain, mset, rng, clears, body_allows)
            sets[mset.name] += moves
            seed_of[mset.name] += [k] * len(moves)
    return sets, seed_of


def measure_sample(world) -> tuple[np.ndarray, np.ndarray]:
    """The simulated hand and the true arm joints now: measurements, never controller input."""
    return world.truth.link_position("hand"), world.truth.joint_state()["arm"]


def setup_trial_at_rest(world, q0, settle_s: float, n_phys: int) -> tuple[np.ndarray, np.ndarray]:
    """Put the arm at q0 and hold it there; returns the last PRE_SAMPLES rest samples."""
    world.set_joints("arm", q0)
    world.command_joints("arm", q0)
    hold = max(PRE_SAMPLES, int(round(settle_s / (n_phys * world.dt_s))))
    hand, joints = [], []
    for _ in range(hold):
        world.step(n_phys)
        h, q = measure_sample(world)
        hand.append(h)
        joints.append(q)
    return np.array(hand[-PRE_SAMPLES:]), np.array(joints[-PRE_SAMPLES:])


def execute(world, reacher: MultimodalReacher, q0, target, p, n_phys: int, *,
            switch_to=None) -> Trace:
    """Run one movement until the simulated hand has settled (or the cap)."""
    dt = n_phys * world.dt_s
    pre_hand, pre_q = setup_trial_at_rest(world, q0, p.settle_s, n_phys)
    reacher.start(q0, target)
    hand0, q_meas0 = measure_sample(world)
    hand, q_meas, tgt = [hand0], [q_meas0], [reacher.target.copy()]
    hold_steps = max(1, int(round(p.settle_hold_s / dt)))
    earliest_end = p.go_ramp_steps + hold_steps
    if switch_to is not None:
        earliest_end = max(earliest_end, p.switch_step + hold_steps)
    slow, capped = 0, True
    for k in range(p.max_steps):
        if switch_to is not None and k == p.switch_step:
            reacher.set_target(switch_to)
        world.command_joints("arm", reacher.step())
        world.step(n_phys)
        h, q = measure_sample(world)
        slow = slow + 1 if np.linalg.norm(h - hand[-1]) < p.settle_speed_m_s * dt else 0
        hand.append(h)
        q_meas.append(q)
        tgt.append(reacher.target.copy())
        if slow >= hold_steps and k + 1 >= earliest_end:
            capped = False
            break
    q_meas = np.array(q_meas)
    # joint velocity by backward differences of the true joint angles sampled each control
    # step: the mean velocity over the step. The simulator's instantaneous joint velocity rings
    # inside a control step (the position servo settles over the physics sub-steps).
    qd = np.diff(np.vstack([pre_q[-1:], q_meas]), axis=0) / dt
    return Trace(np.array(hand), q_meas, qd, np.array(tgt), dt, pre_hand, pre_q, capped)


def score_trace(trace: Trace, lower, upper, p) -> MovementScore:
    """Every per-movement figure of the study, from the recorded samples only."""
    target = trace.targets_m[-1]
    hand = trace.hand_m
    err = np.linalg.norm(hand - target[None, :], axis=1)
    reached = np.nonzero(err <= p.tolerance_m)[0]
    duration = (len(hand) - 1) * trace.dt_s
    reach_time = float(reached[0]) * trace.dt_s if reached.size else float("nan")
    distance = float(np.linalg.norm(target - hand[0]))
    with_rest = np.vstack([trace.pre_hand_m, hand])
    isj = integral_squared_jerk(with_rest, trace.dt_s, pad_at_rest=False,
                                filter_window=p.jerk_filter_samples)
    joint_isj = integral_squared_jerk(np.vstack([trace.pre_q_meas, trace.q_meas]), trace.dt_s,
                                      pad_at_rest=False)
    t = reach_time if reached.size and reach_time > 0 else duration
    lower, upper = np.asarray(lower), np.asarray(upper)
    touching = np.any((trace.q_meas <= lower + p.limit_margin_rad)
                      | (trace.q_meas >= upper - p.limit_margin_rad), axis=1)
    contacts = int(np.sum(touching[1:] & ~touching[:-1]))
    joint_distance = float(np.linalg.norm(trace.q_meas[-1] - trace.q_meas[0]))
    return MovementScore(
        isj=isj, dimensionless_jerk=isj * t ** 5 / max(distance, 1e-9) ** 2, joint_isj=joint_isj,
        joint_dimensionless_jerk=joint_isj * t ** 5 / max(joint_distance, 1e-9) ** 2,
        path_ratio=path_length_m(hand) / max(distance, 1e-9),
        final_error_mm=1000.0 * float(err[-1]), reach_time_s=reach_time, duration_s=duration,
        capped=float(trace.capped), limit_contacts=float(contacts), distance_m=distance)
