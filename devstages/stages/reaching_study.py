"""Stage `reaching_study`: the seed's section 2.4 study of five reaching controllers (Figures 2-5).

Every movement is executed in pybullet: the controller (devstages.control.multimodal) runs on its
internal joint state, as Hersch's did, and its joint command goes to the arm's speed-limited
position servos every control period; the *simulated* hand (true link position, for metrics only)
is sampled every control period and all smoothness figures are computed from those samples.

Measurement conventions (stated because the jerk integral depends on them, FACTS.md):
- time step: the control period `control_period_s` rounded to whole physics steps (the metric
  `control_dt_ms` reports the step actually used); every controller is measured at that step;
- each movement lasts `max_steps` control periods for every controller (no early stop), the
  trajectory is taken at rest before and after (padding), and positions may be smoothed by a
  centred moving average of `jerk_filter_samples` samples (1 = none) before third differences;
- ISJ (m^2/s^5) integrates the whole `max_steps` window; the min-jerk ratio ISJ / (720 D^2 / T^5)
  uses the same window: T = max_steps control periods and D = |hand at the end - hand at onset|,
  so it is >= 1 for any rest-to-rest movement and 1 for a minimum-jerk movement that takes the
  whole window (a bound with T = the movement time below would not bound an ISJ integrated over
  the whole window: an exact minimum-jerk movement scored 0.35 that way);
- movement time T_reach = the time until the hand first comes within `tolerance_m` of the target
  (the seed's termination rule; `max_steps` if never); metric values are means over a set;
- onset jerk: peak hand jerk over the first 12 samples, taken from the jerk of the whole trace
  (never from a cut trace padded at rest, which would invent a stop at the cut).
"""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass

import numpy as np

from devstages.control.multimodal import CONTROLLERS, MultimodalReacher, ReachingGains
from devstages.core.stage import Stage, param
from devstages.metrics.smoothness import (integral_squared_jerk, minimum_jerk_ratio,
                                          onset_peak_jerk, path_length_m, path_ratio,
                                          velocity_jump)

MULTIMODAL_VARIANTS = ("multimodal", "rest", "adaptive")
ONSET_SAMPLES = 12  # control steps of the onset window of go_onset_jerk_ratio
STYLE = {  # the seed's Figure 2 line styles and Figure 3 colours
    "angular": {"color": "tab:blue", "linestyle": ":"},
    "cartesian": {"color": "tab:red", "linestyle": "-."},
    "multimodal": {"color": "tab:green", "linestyle": "--"},
    "rest": {"color": "black", "linestyle": (0, (6, 2, 1, 2, 1, 2))},
    "adaptive": {"color": "saddlebrown", "linestyle": "-"},
}


@dataclass(frozen=True)
class MovementSet:
    """Start and target postures drawn from ctx.rng as fractions of each joint's range.

    A tuple with one value applies to every joint; otherwise one value per joint. Targets are the
    hand positions of the target postures, so every target is reachable; `near_limit_joints`
    random joints of the target posture are put within `near_limit_fraction` of a random limit.
    """

    name: str = param("centre", help="set name used in metric names")
    movements: int = param(6, min=1, max=200, help="movements (start/target pairs) in the set")
    start_low: tuple[float, ...] = param((0.3,), help="start posture: lowest fraction of range")
    start_high: tuple[float, ...] = param((0.7,), help="start posture: highest fraction of range")
    target_low: tuple[float, ...] = param((0.3,), help="target posture: lowest fraction of range")
    target_high: tuple[float, ...] = param((0.7,), help="target posture: highest fraction of range")
    near_limit_joints: int = param(0, min=0, help="target joints placed near a limit")
    near_limit_fraction: float = param(0.05, min=0.0, max=0.5,
                                       help="how near (fraction of range) those joints are")
    min_distance_m: float = param(0.06, min=0.0, unit="m", help="shortest hand movement accepted")
    max_distance_m: float = param(0.3, min=0.0, unit="m", help="longest hand movement accepted")


@dataclass(frozen=True)
class ReachingStudyParams:
    control_period_s: float = param(0.0125, min=0.001, max=0.1, unit="s",
                                    help="control step (rounded to whole physics steps)")
    max_steps: int = param(400, min=10, max=5000, help="control steps per movement (all controllers)")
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
    go_ramp_steps: int = param(40, min=0, help="GO-signal ramp (control steps); 0 = no GO signal")
    go_compare_ramp_steps: int = param(
        40, min=0, help="also run every set with the GO setting toggled (this ramp when the study "
                        "runs without GO); 0 = skip the comparison")
    tolerance_m: float = param(0.01, min=1e-4, unit="m", help="reach tolerance (movement time)")
    jerk_filter_samples: int = param(1, min=1, max=15,
                                     help="odd moving-average width on hand samples before jerk")
    limit_margin_rad: float = param(0.01, min=0.0, unit="rad",
                                    help="a joint closer than this to a limit is in contact")
    settle_s: float = param(0.3, min=0.0, unit="s", help="hold time at the start posture")
    table_clearance_m: float = param(
        0.06, min=0.0, unit="m", help="with a table in the scene: least height of the hand "
        "above it at the start, the target and along the straight line between them")
    movement_sets: tuple[MovementSet, ...] = param(
        (MovementSet(name="centre"),
         MovementSet(name="boundary", start_low=(0.35,), start_high=(0.65,), near_limit_joints=2,
                     near_limit_fraction=0.04)),
        help="movement sets; the study's claims use `centre_set` and `boundary_set`")
    centre_set: str = param("centre", help="name of the set in the workspace centre")
    boundary_set: str = param("boundary", help="name of the set near the workspace boundary")
    grid_cartesian_influence: tuple[float, ...] = param(
        (0.1, 0.3, 1.0, 3.0, 10.0), help="Figure 4 abscissa: Cartesian influences kappa")
    grid_rest_influence: tuple[float, ...] = param(
        (0.0, 0.0003, 0.001, 0.003), help="Figure 4 lines: rest influences rho")
    grid_movements: int = param(3, min=0, help="boundary movements per Figure-4 cell (0: skip)")
    switch_trials: int = param(3, min=0, help="Figure 5: target-switch movements (0: skip)")
    switch_step: int = param(60, min=1, help="control step of the target switch")
    switch_controller: str = param("adaptive", choices=CONTROLLERS,
                                   help="controller used for the switch movements")


@dataclass
class Trace:
    """One executed movement, sampled every control step (index 0 = onset)."""

    hand_m: np.ndarray  # (N+1, 3) simulated hand
    model_hand_m: np.ndarray  # (N+1, 3) controller's model hand (FK of its commands)
    q_cmd: np.ndarray  # (N+1, n)
    q_meas: np.ndarray  # (N+1, n) true joints
    qd_meas: np.ndarray  # (N+1, n)
    targets_m: np.ndarray  # (N+1, 3) target in force at each step
    dt_s: float


@dataclass
class MovementScore:
    isj: float
    isj_model: float
    path_ratio: float
    final_error_mm: float
    limit_contacts: float
    minjerk_ratio: float
    movement_time_s: float
    distance_m: float


def _fractions(values: tuple[float, ...], n: int, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size == 1:
        return np.full(n, float(arr[0]))
    if arr.size != n:
        raise ValueError(f"{what}: give 1 or {n} values, got {arr.size}")
    return arr


class ReachingStudyStage(Stage):
    name = "reaching_study"
    Params = ReachingStudyParams
    requires = ()
    provides = ()
    summary = "the seed's reaching-controller study (Figures 2-5) executed in pybullet"
    retry_keeps_learning = False  # a study measures fixed controllers: a retry re-measures
    default_gate = {
        "cartesian_isj_rank_boundary": {"min": 4},
        "angular_isj_rank_boundary": {"max": 0},
        "angular_path_rank_centre": {"min": 4},
        "angular_path_rank_boundary": {"min": 4},
        "adaptive_isj_rank_boundary": {"max": 1},
        "adaptive_path_vs_angular_boundary": {"max": 1.0},
        "switch_velocity_jump": {"max": 3.0},
    }

    @classmethod
    def check_params(cls, params: ReachingStudyParams, scene, robot) -> list[tuple[str, str]]:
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
        n, joints = len(arm.joints), ", ".join(arm.joints)

        def per_joint(field: str, what: str, values, *, positive: bool = False):
            """`values` broadcast to the arm's joints, or None after recording the problem."""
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

        if params.levers_m is not None:
            per_joint("levers_m", "levers_m", params.levers_m, positive=True)
        per_joint("rest_posture_fraction", "rest_posture_fraction", params.rest_posture_fraction)
        for mset in params.movement_sets:
            for lo_name, hi_name in (("start_low", "start_high"), ("target_low", "target_high")):
                lo, hi = (per_joint("movement_sets", f"set '{mset.name}' {name}",
                                    getattr(mset, name)) for name in (lo_name, hi_name))
                if lo is not None and hi is not None and np.any(lo > hi):
                    bad = [arm.joints[j] for j in np.nonzero(lo > hi)[0]]
                    problems.append(("movement_sets", f"set '{mset.name}': {lo_name} > {hi_name}"
                                     f" for {', '.join(bad)}"))
            if mset.min_distance_m > mset.max_distance_m:
                problems.append(("movement_sets", f"set '{mset.name}': min_distance_m "
                                 f"{mset.min_distance_m:g} > max_distance_m "
                                 f"{mset.max_distance_m:g}"))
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
            if not rhos or min(rhos) < 0.0:
                problems.append(("grid_rest_influence", "give at least one influence, "
                                 "every one >= 0"))
        return problems

    @classmethod
    def metric_names(cls, params: ReachingStudyParams) -> tuple[str, ...]:
        names = ["control_dt_ms"]
        sets = [s.name for s in params.movement_sets]
        for s in sets:
            for c in CONTROLLERS:
                names += [f"{m}_{c}_{s}" for m in ("isj", "isj_model", "path_ratio",
                                                    "final_error_mm", "limit_contacts",
                                                    "minjerk_ratio", "movement_time_s")]
            names += [f"{c}_isj_rank_{s}" for c in CONTROLLERS]
            names += [f"{c}_path_rank_{s}" for c in CONTROLLERS]
            names += [f"adaptive_path_vs_angular_{s}", f"cartesian_isj_over_next_{s}",
                      f"adaptive_beats_multimodal_fraction_{s}"]
        if cls._go_ramp(params):
            for s in sets:
                names += [f"go_isj_ratio_{c}_{s}" for c in CONTROLLERS]
                names += [f"go_alt_{c}_isj_rank_{s}" for c in CONTROLLERS]
            names += [f"go_onset_jerk_ratio_{params.centre_set}"]
        if params.grid_movements > 0:
            names += ["fig4_isj_min", "fig4_best_cartesian_influence", "fig4_best_rest_influence",
                      "fig4_adaptive_best_over_multimodal_best"]
        if params.switch_trials > 0:
            names += ["switch_velocity_jump", "switch_velocity_jump_vs_median",
                      "switch_final_error_mm", "switch_path_ratio"]
        return tuple(names)

    @staticmethod
    def _go_ramp(params) -> int:
        """The GO ramp of the comparison run (0: no comparison)."""
        if params.go_compare_ramp_steps == 0:
            return 0
        return params.go_ramp_steps if params.go_ramp_steps > 0 else params.go_compare_ramp_steps

    @classmethod
    def metric_help(cls):
        return {
            "isj_<controller>_<set>": "integral of squared hand jerk (m^2/s^5) at control_dt_ms",
            "isj_model_<controller>_<set>": "ISJ of the controller's own (kinematic) hand path",
            "path_ratio_<controller>_<set>": "hand path length / straight start-end distance",
            "final_error_mm_<controller>_<set>": "hand-target distance at the end (mm)",
            "limit_contacts_<controller>_<set>": "entries into a joint-limit band per movement",
            "minjerk_ratio_<controller>_<set>": "ISJ / (720 D^2 / T^5) over the same window: "
                                                "T = max_steps periods, D = hand displacement "
                                                "(>= 1; 1 = minimum jerk over the whole window)",
            "movement_time_s_<controller>_<set>": "time until the hand is first within "
                                                  "tolerance_m of the target",
            "go_onset_jerk_ratio_<set>": "peak hand jerk in the first 12 steps, GO over no GO "
                                         "(multimodal; jerk of the whole trace, sliced)",
            "<controller>_isj_rank_<set>": "0 = smoothest of the five controllers, 4 = jerkiest",
            "<controller>_path_rank_<set>": "0 = shortest hand paths, 4 = longest",
            "adaptive_beats_multimodal_fraction_<set>": "share of movements where the adaptive "
                                                        "ISJ is below the multimodal one (paired)",
            "go_isj_ratio_<controller>_<set>": "ISJ with the GO ramp / ISJ without it",
            "go_alt_<controller>_isj_rank_<set>": "ISJ rank with the GO setting toggled",
            "switch_velocity_jump": "largest one-step joint-velocity change at a target switch "
                                    "over the largest change elsewhere in the same movement",
            "switch_velocity_jump_vs_median": "the same change over the median change while moving",
            "switch_path_ratio": "hand path / (start->first target + first->second target)",
        }

    def __init__(self, params: ReachingStudyParams, ctx) -> None:
        super().__init__(params, ctx)
        self._table_top_z_m: float | None = None

    # ------------------------------------------------------------------ set-up helpers
    def _setup(self, ctx):
        world = ctx.world
        group = world.groups["arm"]
        chain = world.chain("hand")
        if tuple(chain.joint_names) != tuple(group.joint_names):
            raise ValueError(f"the hand chain {chain.joint_names} must be the arm group "
                             f"{group.joint_names}")
        n_phys = max(1, int(round(self.params.control_period_s / world.dt_s)))
        return world, group, chain, n_phys, n_phys * world.dt_s

    def _gains(self, controller: str, **over) -> ReachingGains:
        p = self.params
        g = ReachingGains(controller=controller, alpha=p.alpha, beta=p.beta,
                          cartesian_influence=p.cartesian_influence,
                          rest_influence=p.rest_influence,
                          rest_distance_scale_m=p.rest_distance_scale_m,
                          go_ramp_steps=p.go_ramp_steps)
        return dataclasses.replace(g, **over)

    def _reacher(self, chain, gains: ReachingGains, rng) -> MultimodalReacher:
        p = self.params
        lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
        rest = lower + _fractions(p.rest_posture_fraction, lower.size, "rest_posture_fraction") * (
            upper - lower)
        return MultimodalReacher(chain, gains, levers_m=p.levers_m, rest_posture_rad=rest, rng=rng)

    def _clears_table(self, start_m: np.ndarray, target_m: np.ndarray) -> bool:
        """The experimenter only asks for movements the table does not block (its own knowledge
        of the scene, as when it places objects); without a table every movement qualifies."""
        if self._table_top_z_m is None:
            return True
        line = start_m + np.linspace(0.0, 1.0, 11)[:, None] * (target_m - start_m)
        return bool(np.all(line[:, 2] >= self._table_top_z_m + self.params.table_clearance_m))

    def _draw_movements(self, chain, mset: MovementSet, rng) -> list[tuple[np.ndarray, np.ndarray]]:
        lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
        n, span = lower.size, upper - lower
        lo_s, hi_s = (_fractions(v, n, mset.name) for v in (mset.start_low, mset.start_high))
        lo_t, hi_t = (_fractions(v, n, mset.name) for v in (mset.target_low, mset.target_high))
        out: list[tuple[np.ndarray, np.ndarray]] = []
        for _ in range(200 * mset.movements):
            q0 = lower + rng.uniform(lo_s, hi_s) * span
            qt = lower + rng.uniform(lo_t, hi_t) * span
            for j in rng.choice(n, size=min(mset.near_limit_joints, n), replace=False):
                depth = rng.uniform(0.0, mset.near_limit_fraction) * span[j]
                qt[j] = lower[j] + depth if rng.random() < 0.5 else upper[j] - depth
            d = np.linalg.norm(chain.position(qt) - chain.position(q0))
            if mset.min_distance_m <= d <= mset.max_distance_m and \
                    self._clears_table(chain.position(q0), chain.position(qt)):
                out.append((q0, chain.position(qt)))
                if len(out) == mset.movements:
                    return out
        raise ValueError(f"movement set {mset.name!r}: could not draw {mset.movements} movements "
                         f"with hand distance in [{mset.min_distance_m}, {mset.max_distance_m}] m")

    # ------------------------------------------------------------------ one movement
    def _execute(self, ctx, reacher: MultimodalReacher, q0, target, *, switch_to=None) -> Trace:
        world, _, chain, n_phys, dt = self._setup(ctx)
        p = self.params
        world.set_joints("arm", q0)
        world.command_joints("arm", q0)
        world.step(max(1, int(round(p.settle_s / world.dt_s))))
        reacher.start(q0, target)
        hand, model, q_cmd, q_meas, tgt = [], [], [], [], []

        def sample(cmd):
            hand.append(world.truth.link_position("hand"))
            model.append(chain.position(cmd))
            q_cmd.append(np.array(cmd, dtype=float))
            q_meas.append(world.truth.joint_state()["arm"])

            tgt.append(reacher.target.copy())

        sample(np.asarray(q0, dtype=float))
        for k in range(p.max_steps):
            if switch_to is not None and k == p.switch_step:
                reacher.set_target(switch_to)
            cmd = reacher.step()
            world.command_joints("arm", cmd)
            world.step(n_phys)
            sample(cmd)
        q_meas = np.array(q_meas)
        # joint velocity by backward differences of the true joint angles sampled each control
        # step: the mean velocity over the step, at the hand's sampling instants. The simulator's
        # instantaneous joint velocity rings inside a control step (the position servo settles
        # over the physics sub-steps; at slow speeds it can even have the opposite sign).
        qd = np.vstack([np.zeros((1, q_meas.shape[1])), np.diff(q_meas, axis=0) / dt])
        return Trace(np.array(hand), np.array(model), np.array(q_cmd), q_meas, qd,
                     np.array(tgt), dt)

    def _score(self, trace: Trace, chain) -> MovementScore:
        p = self.params
        target = trace.targets_m[-1]
        err = np.linalg.norm(trace.hand_m - target[None, :], axis=1)
        reached = np.nonzero(err <= p.tolerance_m)[0]
        steps = int(reached[0]) if reached.size else len(err) - 1
        duration = max(steps, 1) * trace.dt_s
        distance = float(np.linalg.norm(target - trace.hand_m[0]))
        isj = integral_squared_jerk(trace.hand_m, trace.dt_s, filter_window=p.jerk_filter_samples)
        minjerk = minimum_jerk_ratio(trace.hand_m, trace.dt_s, filter_window=p.jerk_filter_samples)
        isj_model = integral_squared_jerk(trace.model_hand_m, trace.dt_s)
        lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
        touching = np.any((trace.q_meas <= lower + p.limit_margin_rad)
                          | (trace.q_meas >= upper - p.limit_margin_rad), axis=1)
        contacts = int(np.sum(touching[1:] & ~touching[:-1]))
        return MovementScore(isj=isj, isj_model=isj_model, path_ratio=path_ratio(trace.hand_m),
                             final_error_mm=1000.0 * float(err[-1]),
                             limit_contacts=float(contacts),
                             minjerk_ratio=minjerk,
                             movement_time_s=duration, distance_m=distance)

    # ------------------------------------------------------------------ the study
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        world, group, chain, n_phys, dt = self._setup(ctx)
        metrics: dict[str, float] = {"control_dt_ms": 1000.0 * dt}
        self._table_top_z_m = world.experimenter.table_top_z_m()
        sets = {s.name: self._draw_movements(chain, s, ctx.rng) for s in p.movement_sets}
        for needed in (p.centre_set, p.boundary_set):
            if needed not in sets:
                raise ValueError(f"no movement set named {needed!r}; sets: {sorted(sets)}")
        total = sum(len(m) for m in sets.values()) * len(CONTROLLERS)
        done = 0
        traces: dict[tuple[str, str], list[Trace]] = {}
        scores: dict[tuple[str, str], list[MovementScore]] = {}
        for set_name, moves in sets.items():
            for c in CONTROLLERS:
                reacher = self._reacher(chain, self._gains(c), np.random.default_rng(1))
                for i, (q0, target) in enumerate(moves):
                    tr = self._execute(ctx, reacher, q0, target)
                    sc = self._score(tr, chain)
                    traces.setdefault((c, set_name), []).append(tr)
                    scores.setdefault((c, set_name), []).append(sc)
                    ctx.log("movement", {"set": set_name, "controller": c, "index": i,
                                         **dataclasses.asdict(sc)})
                    done += 1
                    ctx.progress(done, total, **{f"isj_{c}_{set_name}": sc.isj})
            self._set_metrics(metrics, scores, set_name)

        if self._go_ramp(p):
            self._go_comparison(ctx, chain, sets, traces, metrics)
        grid = self._figure4(ctx, chain, sets[p.boundary_set], metrics) if p.grid_movements else None
        switch = self._figure5(ctx, chain, metrics) if p.switch_trials else None

        self._plots(ctx, traces, metrics, grid, switch)
        return {k: float(v) for k, v in metrics.items()}

    def _set_metrics(self, metrics, scores, s: str) -> None:
        for c in CONTROLLERS:
            rows = scores[(c, s)]
            for field in ("isj", "isj_model", "path_ratio", "final_error_mm", "limit_contacts",
                          "minjerk_ratio", "movement_time_s"):
                metrics[f"{field}_{c}_{s}"] = float(np.mean([getattr(r, field) for r in rows]))
        isj = np.array([metrics[f"isj_{c}_{s}"] for c in CONTROLLERS])
        paths = np.array([metrics[f"path_ratio_{c}_{s}"] for c in CONTROLLERS])
        for c, r in zip(CONTROLLERS, np.argsort(np.argsort(isj))):
            metrics[f"{c}_isj_rank_{s}"] = float(r)
        for c, r in zip(CONTROLLERS, np.argsort(np.argsort(paths))):
            metrics[f"{c}_path_rank_{s}"] = float(r)
        metrics[f"adaptive_path_vs_angular_{s}"] = (metrics[f"path_ratio_adaptive_{s}"]
                                                   / metrics[f"path_ratio_angular_{s}"])
        paired = [a.isj < m.isj for a, m in zip(scores[("adaptive", s)], scores[("multimodal", s)])]
        metrics[f"adaptive_beats_multimodal_fraction_{s}"] = float(np.mean(paired))
        others = [metrics[f"isj_{c}_{s}"] for c in CONTROLLERS if c != "cartesian"]
        metrics[f"cartesian_isj_over_next_{s}"] = metrics[f"isj_cartesian_{s}"] / max(others)

    def _go_comparison(self, ctx, chain, sets, traces, metrics) -> None:
        """Every set again with the GO signal toggled: what the onset acceleration step costs."""
        p = self.params
        ramp = self._go_ramp(p)
        alt_ramp = 0 if p.go_ramp_steps > 0 else ramp  # the toggled setting
        self.go_traces = {}
        for s, moves in sets.items():
            alt_isj = {}
            for c in CONTROLLERS:
                reacher = self._reacher(chain, self._gains(c, go_ramp_steps=alt_ramp),
                                        np.random.default_rng(1))
                rows = []
                for i, (q0, target) in enumerate(moves):
                    tr = self._execute(ctx, reacher, q0, target)
                    rows.append(self._score(tr, chain).isj)
                    self.go_traces.setdefault((c, s), []).append(tr)
                alt_isj[c] = float(np.mean(rows))
                with_go, without = ((metrics[f"isj_{c}_{s}"], alt_isj[c]) if p.go_ramp_steps > 0
                                    else (alt_isj[c], metrics[f"isj_{c}_{s}"]))
                metrics[f"go_isj_ratio_{c}_{s}"] = with_go / without
            ranks = np.argsort(np.argsort([alt_isj[c] for c in CONTROLLERS]))
            for c, r in zip(CONTROLLERS, ranks):
                metrics[f"go_alt_{c}_isj_rank_{s}"] = float(r)
        # peak hand jerk in the first ONSET_SAMPLES control steps, with GO over without
        # (multimodal, centre); the jerk of the whole trace, sliced (see onset_peak_jerk)
        ratios = []
        for main, alt in zip(traces[("multimodal", p.centre_set)],
                             self.go_traces[("multimodal", p.centre_set)]):
            peak = [onset_peak_jerk(t.hand_m, t.dt_s, ONSET_SAMPLES) for t in (main, alt)]
            ratios.append(peak[0] / peak[1] if p.go_ramp_steps > 0 else peak[1] / peak[0])
        metrics[f"go_onset_jerk_ratio_{p.centre_set}"] = float(np.mean(ratios))

    def _figure4(self, ctx, chain, moves, metrics):
        """ISJ of the boundary movements over Cartesian influence x rest influence (+ adaptive)."""
        p = self.params
        moves = moves[:p.grid_movements]
        kappas, rhos = p.grid_cartesian_influence, p.grid_rest_influence
        table = np.full((len(rhos) + 1, len(kappas)), np.nan)  # last row: adaptive
        paths = np.full_like(table, np.nan)
        for j, kappa in enumerate(kappas):
            rows = [("rest" if rho > 0 else "multimodal", rho) for rho in rhos] + [("adaptive", 0.0)]
            for i, (c, rho) in enumerate(rows):
                reacher = self._reacher(chain, self._gains(c, cartesian_influence=kappa,
                                                           rest_influence=rho),
                                        np.random.default_rng(1))
                cell = [self._score(self._execute(ctx, reacher, q0, t), chain) for q0, t in moves]
                table[i, j] = float(np.mean([sc.isj for sc in cell]))
                paths[i, j] = float(np.mean([sc.path_ratio for sc in cell]))
        mm = table[:-1]
        i, j = np.unravel_index(np.nanargmin(mm), mm.shape)
        metrics["fig4_isj_min"] = float(np.nanmin(table))
        metrics["fig4_best_cartesian_influence"] = float(kappas[j])
        metrics["fig4_best_rest_influence"] = float(rhos[i])
        metrics["fig4_adaptive_best_over_multimodal_best"] = float(np.nanmin(table[-1]) / mm[i, j])
        labels = [f"rest rho={r:g}" if r > 0 else "multimodal (rho=0)" for r in rhos] + ["adaptive"]
        ctx.out_dir.mkdir(parents=True, exist_ok=True)
        with open(ctx.out_dir / f"{ctx.label}_fig4_isj.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["row"] + [f"kappa={k:g}" for k in kappas])
            for lab, row in zip(labels, table):
                w.writerow([lab] + [f"{v:.6g}" for v in row])
            w.writerow([])
            w.writerow(["path ratio"] + [f"kappa={k:g}" for k in kappas])
            for lab, row in zip(labels, paths):
                w.writerow([lab] + [f"{v:.4f}" for v in row])
        ctx.log("fig4", {"kappa": list(kappas), "rho": list(rhos), "rows": labels,
                         "isj_m2_s5": table.tolist(), "path_ratio": paths.tolist()})
        return {"kappas": kappas, "labels": labels, "table": table, "paths": paths}

    def _figure5(self, ctx, chain, metrics):
        """Target switch mid-reach: velocity continuity and a smooth path."""
        p = self.params
        rng = np.random.default_rng(ctx.rng.integers(2 ** 31))
        centre = next(s for s in p.movement_sets if s.name == p.centre_set)
        moves = self._draw_movements(chain, dataclasses.replace(centre, movements=2 * p.switch_trials),
                                     rng)
        jumps, jumps_median, errors, ratios, first = [], [], [], [], None
        for k in range(p.switch_trials):
            (q0, t1), (_, t2) = moves[2 * k], moves[2 * k + 1]
            reacher = self._reacher(chain, self._gains(p.switch_controller), np.random.default_rng(1))
            tr = self._execute(ctx, reacher, q0, t1, switch_to=t2)
            jump, jump_median = velocity_jump(tr.qd_meas, p.switch_step)
            jumps.append(jump)
            jumps_median.append(jump_median)
            errors.append(1000.0 * float(np.linalg.norm(tr.hand_m[-1] - t2)))
            ratios.append(path_length_m(tr.hand_m) / (np.linalg.norm(t1 - tr.hand_m[0])
                                                      + np.linalg.norm(t2 - t1)))
            first = first or (tr, t1, t2)
        metrics["switch_velocity_jump_vs_median"] = float(max(jumps_median))
        metrics["switch_velocity_jump"] = float(max(jumps))
        metrics["switch_final_error_mm"] = float(max(errors))
        metrics["switch_path_ratio"] = float(np.mean(ratios))
        return first

    # ------------------------------------------------------------------ plots
    def _plots(self, ctx, traces, metrics, grid, switch) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        p = self.params
        ctx.plots_dir.mkdir(parents=True, exist_ok=True)
        out = ctx.plots_dir
        label = ctx.label

        # Figure 2: hand paths, one movement per set, the five controllers
        sets = (p.centre_set, p.boundary_set)
        fig, axes = plt.subplots(2, 2, figsize=(11, 9))
        for col, s in enumerate(sets):
            views = ((0, 1, ("x forward (m)", "y left (m)")), (0, 2, ("x forward (m)", "z up (m)")))
            for row, (a, b, names) in enumerate(views):
                ax = axes[row, col]
                for c in CONTROLLERS:
                    h = traces[(c, s)][0].hand_m
                    ax.plot(h[:, a], h[:, b], label=c, linewidth=1.8, **STYLE[c])
                t = traces[(CONTROLLERS[0], s)][0]
                ax.plot(*t.hand_m[0, [a, b]], "ko", label="start")
                ax.plot(*t.targets_m[-1, [a, b]], "k*", markersize=12, label="target")
                ax.set_xlabel(names[0]); ax.set_ylabel(names[1]); ax.set_aspect("equal", "datalim")
                ax.set_title(f"{s} movement: {'top' if row == 0 else 'side'} view")
                ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle("Figure 2: simulated hand paths of the five controllers (seed line styles)")
        fig.tight_layout(); fig.savefig(out / f"{label}_fig2_hand_paths.png", dpi=90); plt.close(fig)

        # Figure 3: joint angle, velocity, acceleration for the boundary movement
        tr0 = traces[(CONTROLLERS[0], p.boundary_set)][0]
        n = tr0.q_meas.shape[1]
        names = list(ctx.world.groups["arm"].joint_names)
        fig, axes = plt.subplots(n, 3, figsize=(12, 2.2 * n + 1), sharex=True, squeeze=False)
        for c in CONTROLLERS:
            tr = traces[(c, p.boundary_set)][0]
            t = np.arange(len(tr.q_meas)) * tr.dt_s
            qdd = np.gradient(tr.qd_meas, tr.dt_s, axis=0)
            for j in range(n):
                for k, y in enumerate((tr.q_meas[:, j], tr.qd_meas[:, j], qdd[:, j])):
                    axes[j, k].plot(t, y, color=STYLE[c]["color"], label=c, linewidth=1.2)
        for j in range(n):
            axes[j, 0].set_ylabel(f"{names[j]}")
        for k, title in enumerate(("angle (rad)", "velocity (rad/s)", "acceleration (rad/s^2)")):
            axes[0, k].set_title(title); axes[-1, k].set_xlabel("time (s)")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle("Figure 3: joints during the boundary movement of Figure 2 (simulated arm)\n"
                     "blue angular, red Cartesian, green multimodal, black rest, brown adaptive")
        fig.tight_layout(); fig.savefig(out / f"{label}_fig3_joints.png", dpi=90); plt.close(fig)

        # ISJ and path ratio summary per set
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        x = np.arange(len(CONTROLLERS))
        for k, s in enumerate(sets):
            axes[0].bar(x + 0.4 * k, [metrics[f"isj_{c}_{s}"] for c in CONTROLLERS], 0.4, label=s)
            axes[1].bar(x + 0.4 * k, [metrics[f"path_ratio_{c}_{s}"] for c in CONTROLLERS], 0.4,
                        label=s)
        axes[0].set_yscale("log"); axes[0].set_ylabel("mean ISJ (m^2/s^5)")
        axes[1].set_ylabel("mean hand path / straight distance"); axes[1].set_ylim(bottom=0.9)
        for ax in axes:
            ax.set_xticks(x + 0.2, CONTROLLERS, rotation=20); ax.legend(); ax.grid(alpha=0.3, axis="y")
        fig.suptitle(f"Smoothness and path length per controller (control step {1000 * tr0.dt_s:.1f} ms)")
        fig.tight_layout(); fig.savefig(out / f"{label}_summary.png", dpi=90); plt.close(fig)

        # Figure 4: ISJ over Cartesian influence, one line per rest influence, adaptive diamonds
        if grid is not None:
            fig, axes = plt.subplots(1, 2, figsize=(13, 5))
            for lab, row, prow in zip(grid["labels"], grid["table"], grid["paths"]):
                style = dict(marker="D", color="saddlebrown") if lab == "adaptive" else dict(marker="o")
                axes[0].plot(grid["kappas"], row, label=lab, **style)
                axes[1].plot(grid["kappas"], prow, label=lab, **style)
            axes[0].set_yscale("log")
            axes[0].set_ylabel("mean ISJ of the boundary movements (m^2/s^5)")
            axes[0].set_title("Figure 4: ISJ over Cartesian and rest influence")
            axes[1].set_ylabel("mean hand path / straight distance")
            axes[1].set_title("the other side of the trade-off: hand path length")
            for ax in axes:
                ax.set_xscale("log")
                ax.set_xlabel("Cartesian influence kappa (W^x relative to lever^2 W^theta)")
                ax.grid(alpha=0.3, which="both"); ax.legend(fontsize=8)
            fig.tight_layout(); fig.savefig(out / f"{label}_fig4_isj_grid.png", dpi=90); plt.close(fig)

        # Figure 5: target switch
        if switch is not None:
            tr, t1, t2 = switch
            fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
            h = tr.hand_m
            spread = np.ptp(np.vstack([h, t1[None], t2[None]]), axis=0)
            a, b = np.argsort(spread)[::-1][:2]
            axn = "xyz"
            s = p.switch_step
            axes[0].plot(h[:s + 1, a], h[:s + 1, b], color="tab:gray", label="before the switch")
            axes[0].plot(h[s:, a], h[s:, b], color="saddlebrown", label="after the switch")
            axes[0].plot(t1[a], t1[b], "kx", markersize=10, label="first target")
            axes[0].plot(t2[a], t2[b], "k*", markersize=12, label="second target")
            axes[0].set_xlabel(f"{axn[a]} (m)"); axes[0].set_ylabel(f"{axn[b]} (m)")
            axes[0].set_aspect("equal", "datalim"); axes[0].legend(fontsize=8); axes[0].grid(alpha=0.3)
            axes[0].set_title(f"hand path ({p.switch_controller} controller)")
            t = np.arange(len(tr.qd_meas)) * tr.dt_s
            for j in range(tr.qd_meas.shape[1]):
                axes[1].plot(t, tr.qd_meas[:, j], label=names[j])
            axes[1].axvline(s * tr.dt_s, color="k", linestyle=":", label="switch")
            axes[1].set_xlabel("time (s)"); axes[1].set_ylabel("joint velocity (rad/s)")
            axes[1].legend(fontsize=8); axes[1].grid(alpha=0.3)
            axes[1].set_title("joint velocities stay continuous at the switch")
            fig.suptitle("Figure 5: a target switch mid-reach")
            fig.tight_layout(); fig.savefig(out / f"{label}_fig5_switch.png", dpi=90); plt.close(fig)

        # GO signal: hand speed and acceleration at onset with and without the ramp
        go = getattr(self, "go_traces", None)
        if go:
            fig, axes = plt.subplots(1, 2, figsize=(11, 4))
            main = traces[("multimodal", p.centre_set)][0]
            alt = go[("multimodal", p.centre_set)][0]
            alt_ramp = 0 if p.go_ramp_steps > 0 else self._go_ramp(p)
            for tr, ramp in ((main, p.go_ramp_steps), (alt, alt_ramp)):
                lab = f"GO ramp {ramp} steps" if ramp else "no GO signal"
                t = np.arange(len(tr.hand_m)) * tr.dt_s
                v = np.gradient(tr.hand_m, tr.dt_s, axis=0)
                acc = np.gradient(v, tr.dt_s, axis=0)
                axes[0].plot(t, np.linalg.norm(v, axis=1), label=lab)
                axes[1].plot(t, np.linalg.norm(acc, axis=1), label=lab)
            axes[0].set_ylabel("hand speed (m/s)"); axes[1].set_ylabel("hand acceleration (m/s^2)")
            for ax in axes:
                ax.set_xlabel("time (s)"); ax.legend(); ax.grid(alpha=0.3)
            fig.suptitle("GO signal: the ramp removes the acceleration step at onset "
                         "(multimodal, first centre movement)")
            fig.tight_layout(); fig.savefig(out / f"{label}_go_signal.png", dpi=90); plt.close(fig)
