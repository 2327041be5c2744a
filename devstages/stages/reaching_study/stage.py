"""Stage `reaching_study`: D5.2's section 2.4 study of five reaching controllers (Figures 2-5).

Every movement is executed in pybullet (experiment.py states the measurement protocol: each
movement runs until the simulated hand has settled, nothing is padded). The five controllers run
the same movements, drawn `movement_seeds` times from the stage's rng; the Figure 4 grid sweeps
the Cartesian influence kappa (the adaptive amplitude A) and the rest weight rho over the first
`grid_movements` boundary movements of every draw; a few movements switch target mid-reach
(Figure 5). claims.py tests what D5.2 claims and the stage provides the `claims` table; the
gate is one 0/1 metric per claim, so a failing claim is named in the run's verdict.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from devstages.control.fast_chain import CachedChain
from devstages.control.multimodal import CONTROLLERS, MultimodalReacher, ReachingGains
from devstages.core.stage import Stage
from devstages.metrics.smoothness import onset_peak_jerk, path_length_m, velocity_jump
from devstages.metrics.stats import paired_compare
from devstages.stages.reaching_study import analysis, plots
from devstages.stages.reaching_study.analysis import Grid
from devstages.stages.reaching_study.claims import StudyData, evaluate_claims
from devstages.stages.reaching_study.experiment import (Trace, draw_movements, draw_sets,
                                                        execute, fractions,
                                                        free_of_self_contact, score_trace)
from devstages.stages.reaching_study.params import ReachingStudyParams, check_params
from devstages.stages.reaching_study.topics import TOPICS

GATED_CLAIMS = ("cartesian_jerkiest_boundary", "angular_smoothest_joints_boundary",
                "angular_longer_paths_centre", "adaptive_lowest_isj_boundary",
                "switch_velocity_continuous", "reaches_targets")
ONSET_SAMPLES = 12  # control steps of the onset window of go_onset_jerk_ratio


def gated_claims(params: ReachingStudyParams) -> tuple[str, ...]:
    out = list(GATED_CLAIMS)
    if params.grid_movements == 0 or len(params.grid_cartesian_influence) < 3:
        out.remove("adaptive_lowest_isj_boundary")
    if params.switch_trials == 0:
        out.remove("switch_velocity_continuous")
    return tuple(out)


class ReachingStudyStage(Stage):
    name = "reaching_study"
    topics = TOPICS
    Params = ReachingStudyParams
    requires = ()
    provides = ("claims",)
    robot_needs = {"groups": ("arm",), "tips": ("hand",)}
    summary = "D5.2's reaching-controller study (Figures 2-5) executed in pybullet"
    retry_keeps_learning = False  # a study measures fixed controllers: a retry re-measures
    default_gate = {f"claim_{c}": {"min": 1} for c in GATED_CLAIMS}

    @classmethod
    def check_params(cls, params: ReachingStudyParams, scene, robot) -> list[tuple[str, str]]:
        return check_params(params, robot)

    @classmethod
    def metric_names(cls, params: ReachingStudyParams) -> tuple[str, ...]:
        names = ["control_dt_ms", "claims_total", "claims_held"]
        names += [f"claim_{c}" for c in gated_claims(params)]
        names += analysis.set_metric_names([s.name for s in params.movement_sets])
        if cls._go_ramp(params):
            names += [f"go_isj_ratio_{c}_{s.name}" for s in params.movement_sets
                      for c in CONTROLLERS]
            names += [f"go_onset_jerk_ratio_{params.centre_set}"]
        if params.grid_movements > 0:
            names += analysis.grid_metric_names(params.grid_rest_influence)
        if params.switch_trials > 0:
            names += ["switch_velocity_jump", "switch_velocity_jump_vs_median",
                      "switch_final_error_mm", "switch_path_ratio"]
        return tuple(names)

    @classmethod
    def metric_help(cls):
        return {**analysis.METRIC_HELP,
                "go_isj_ratio_<controller>_<set>": "median paired ISJ ratio, GO ramp / no GO "
                                                   "(seed 0's movements)",
                "go_onset_jerk_ratio_<set>": "peak hand jerk in the first 12 steps, GO over no "
                                             "GO (multimodal, median over movements)",
                "switch_velocity_jump_vs_median": "the switch's velocity change over the median "
                                                  "change while moving",
                "switch_path_ratio": "hand path / (start->first target + first->second target)"}

    @staticmethod
    def _go_ramp(params) -> int:
        """The GO ramp of the comparison run (0: no comparison)."""
        if params.go_compare_ramp_steps == 0:
            return 0
        return params.go_ramp_steps if params.go_ramp_steps > 0 else params.go_compare_ramp_steps

    def __init__(self, params: ReachingStudyParams, ctx) -> None:
        super().__init__(params, ctx)
        self._table_top_z_m: float | None = None

    # ------------------------------------------------------------------ set-up helpers
    def _gains(self, controller: str, **over) -> ReachingGains:
        p = self.params
        g = ReachingGains(controller=controller, alpha=p.alpha, beta=p.beta,
                          cartesian_influence=p.cartesian_influence,
                          rest_influence=p.rest_influence,
                          rest_distance_scale_m=p.rest_distance_scale_m,
                          go_ramp_steps=p.go_ramp_steps)
        return dataclasses.replace(g, **over)

    def _reacher(self, gains: ReachingGains, index: int) -> MultimodalReacher:
        """A fresh controller per movement; its IK restarts seeded by the movement's index, so
        every controller gets the same joint-space target for the same movement."""
        p, chain = self.params, self._chain
        lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
        rest = lower + fractions(p.rest_posture_fraction, lower.size, "rest_posture_fraction") * (
            upper - lower)
        return MultimodalReacher(chain, gains, levers_m=p.levers_m, rest_posture_rad=rest,
                                 rng=np.random.default_rng(1000 + index))

    def _clears_table(self, start_m: np.ndarray, target_m: np.ndarray) -> bool:
        """The experimenter only asks for movements the table does not block (its own knowledge
        of the scene, as when it places objects); without a table every movement qualifies."""
        if self._table_top_z_m is None:
            return True
        line = start_m + np.linspace(0.0, 1.0, 11)[:, None] * (target_m - start_m)
        return bool(np.all(line[:, 2] >= self._table_top_z_m + self.params.table_clearance_m))

    def _run_movements(self, ctx, gains: ReachingGains, moves, *, log_as=None) -> tuple[list, list]:
        """Execute and score `moves` with one controller; returns (traces, scores)."""
        traces, scores = [], []
        chain = self._chain
        for i, (q0, target, _) in enumerate(moves):
            tr = execute(ctx.world, self._reacher(gains, i), q0, target, self.params, self._n_phys)
            sc = score_trace(tr, chain.lower, chain.upper, self.params)
            traces.append(tr)
            scores.append(sc)
            if log_as is not None:
                ctx.log("movement", {**log_as, "index": i, **dataclasses.asdict(sc)})
            self._done += 1
            ctx.progress(self._done, self._total, **{"isj": sc.isj})
        return traces, scores

    # ------------------------------------------------------------------ the study
    def run(self, ctx, attempt: int) -> dict[str, float]:
        p = self.params
        world = ctx.world
        chain = world.chain("hand")
        group = world.groups["arm"]
        if tuple(chain.joint_names) != tuple(group.joint_names):
            raise ValueError(f"the hand chain {chain.joint_names} must be the arm group "
                             f"{group.joint_names}")
        self._chain = CachedChain(chain)
        self._n_phys = max(1, int(round(p.control_period_s / world.dt_s)))
        dt = self._n_phys * world.dt_s
        metrics: dict[str, float] = {"control_dt_ms": 1000.0 * dt}
        self._table_top_z_m = world.experimenter.table_top_z_m()

        # the movements: movement_seeds independent draws, each from a generator of ctx.rng
        draw_seeds = ctx.rng.integers(2 ** 31, size=p.movement_seeds)
        sets, seed_of = draw_sets(world, self._chain, p, draw_seeds, self._clears_table)
        boundary = sets[p.boundary_set]
        grid_index = [i for i, k in enumerate(seed_of[p.boundary_set])
                      if i - seed_of[p.boundary_set].index(k) < p.grid_movements]
        rows = analysis.grid_rows(p.grid_rest_influence) if p.grid_movements else []
        self._total = (sum(len(m) for m in sets.values()) * len(CONTROLLERS)
                       + len(grid_index) * len(rows) * len(p.grid_cartesian_influence)
                       + p.switch_trials)
        self._done = 0

        traces: dict[tuple[str, str], list[Trace]] = {}
        scores: dict[tuple[str, str], list] = {}
        for s, moves in sets.items():
            for c in CONTROLLERS:
                trs, scs = self._run_movements(ctx, self._gains(c), moves,
                                               log_as={"set": s, "controller": c})
                traces[(c, s)], scores[(c, s)] = trs, scs
        metrics.update(analysis.set_metrics(scores, list(sets)))

        go = self._go_comparison(ctx, sets, seed_of, traces, scores, metrics) \
            if self._go_ramp(p) else None
        grid = None
        if p.grid_movements:
            grid = self._figure4(ctx, [boundary[i] for i in grid_index], rows,
                                 np.array([seed_of[p.boundary_set][i] for i in grid_index]))
            metrics.update(analysis.grid_metrics(grid))
        switch, jumps = self._figure5(ctx, metrics) if p.switch_trials else (None, [])

        data = StudyData(scores, {s: np.array(v) for s, v in seed_of.items()}, grid, jumps)
        table = evaluate_claims(data, p, rng=np.random.default_rng(int(ctx.rng.integers(2 ** 31))))
        metrics.update(table.metrics())
        self._write_claims(ctx, table)
        ctx.provide("claims", table)
        if p.plots:
            plots.draw_all(ctx.plots_dir, ctx.label, p, list(group.joint_names),
                           {k: v[0] for k, v in traces.items()}, scores, grid, switch, go)
        return {k: float(v) for k, v in metrics.items()}

    def _write_claims(self, ctx, table) -> None:
        """The table beside the run (also when a claim fails and no product is saved)."""
        ctx.out_dir.mkdir(parents=True, exist_ok=True)
        (ctx.out_dir / f"{ctx.label}_claims.md").write_text(table.to_markdown())
        table.save(ctx.out_dir / f"{ctx.label}_claims.json")
        for row in table.rows:
            ctx.log("claim", {"id": row.id, "holds": row.holds, "gated": row.gated,
                              "value": row.value, "interval": list(row.interval),
                              "claim": row.claim, "seed_words": row.seed_words,
                              "measure": row.measure})
        for row in table.failing():
            ctx.recorder.log_line("warning", f"{ctx.label}: claim '{row.id}' does not hold: "
                                  f"{row.claim} (value {row.value:.4g})", ctx.time_ns,
                                  name=ctx.label)

    def _go_comparison(self, ctx, sets, seed_of, traces, scores, metrics):
        """Seed 0's movements again with the GO setting toggled: what the onset step costs."""
        p = self.params
        alt_ramp = 0 if p.go_ramp_steps > 0 else self._go_ramp(p)
        first = None
        for s, moves in sets.items():
            keep = [i for i, k in enumerate(seed_of[s]) if k == 0]
            for c in CONTROLLERS:
                trs, scs = self._run_movements(ctx, self._gains(c, go_ramp_steps=alt_ramp),
                                               [moves[i] for i in keep])
                main = [scores[(c, s)][i].isj for i in keep]
                alt = [sc.isj for sc in scs]
                with_go, without = (main, alt) if p.go_ramp_steps > 0 else (alt, main)
                metrics[f"go_isj_ratio_{c}_{s}"] = paired_compare(with_go, without).median_ratio
                if c == "multimodal" and s == p.centre_set:
                    pairs = [(traces[(c, s)][i], tr) for i, tr in zip(keep, trs)]
                    first = (*pairs[0], (p.go_ramp_steps, alt_ramp))
                    ratios = []
                    for tr_main, tr_alt in pairs:
                        peaks = [onset_peak_jerk(np.vstack([t.pre_hand_m, t.hand_m]), t.dt_s,
                                                 ONSET_SAMPLES) for t in (tr_main, tr_alt)]
                        ratios.append(peaks[0] / peaks[1] if p.go_ramp_steps > 0
                                      else peaks[1] / peaks[0])
                    metrics[f"go_onset_jerk_ratio_{p.centre_set}"] = float(np.median(ratios))
        return first

    def _figure4(self, ctx, moves, rows, seeds) -> Grid:
        """Hand ISJ of the same boundary movements over kappa (A) x rho (+ adaptive)."""
        p = self.params
        kappas = tuple(p.grid_cartesian_influence)
        shape = (len(rows), len(kappas), len(moves))
        isj, paths, errors = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
        for j, kappa in enumerate(kappas):
            for i, (_, c, rho) in enumerate(rows):
                gains = self._gains(c, cartesian_influence=kappa, rest_influence=rho)
                _, cell = self._run_movements(ctx, gains, moves)
                isj[i, j] = [sc.isj for sc in cell]
                paths[i, j] = [sc.path_ratio for sc in cell]
                errors[i, j] = [sc.final_error_mm for sc in cell]
        grid = Grid(kappas, rows, isj, paths, errors, seeds)
        cells = grid.cells()
        ctx.out_dir.mkdir(parents=True, exist_ok=True)
        with open(ctx.out_dir / f"{ctx.label}_fig4_isj.csv", "w") as fh:
            fh.write("row," + ",".join(f"kappa={k:g}" for k in kappas) + "\n")
            for (lab, _, _), row in zip(rows, cells):
                fh.write(f"{lab}," + ",".join(f"{v:.6g}" for v in row) + "\n")
        medians = np.median(paths, axis=2)
        ctx.log("fig4", {"kappa": list(kappas), "rows": [
            {"name": r[0], "isj_geomean_m2_s5": cells[i].tolist(),
             "path_ratio_median": medians[i].tolist()} for i, r in enumerate(rows)],
                         "movements": len(moves)})
        return grid

    def _figure5(self, ctx, metrics):
        """Target switch mid-reach: velocity continuity and a smooth path."""
        p = self.params
        rng = np.random.default_rng(ctx.rng.integers(2 ** 31))
        centre = next(s for s in p.movement_sets if s.name == p.centre_set)
        moves = draw_movements(self._chain, dataclasses.replace(
            centre, movements=2 * p.switch_trials), rng, self._clears_table,
            free_of_self_contact(ctx.world, p.body_clearance_m))
        jumps, jumps_median, errors, ratios, first = [], [], [], [], None
        for k in range(p.switch_trials):
            (q0, t1, _), (_, t2, _) = moves[2 * k], moves[2 * k + 1]
            reacher = self._reacher(self._gains(p.switch_controller), 10_000 + k)
            tr = execute(ctx.world, reacher, q0, t1, p, self._n_phys, switch_to=t2)
            jump, jump_median = velocity_jump(tr.qd_meas, p.switch_step)
            jumps.append(jump)
            jumps_median.append(jump_median)
            errors.append(1000.0 * float(np.linalg.norm(tr.hand_m[-1] - t2)))
            ratios.append(path_length_m(tr.hand_m) / (np.linalg.norm(t1 - tr.hand_m[0])
                                                      + np.linalg.norm(t2 - t1)))
            first = first or (tr, t1, t2)
            self._done += 1
            ctx.progress(self._done, self._total, switch_velocity_jump=jump)
        metrics["switch_velocity_jump_vs_median"] = float(max(jumps_median))
        metrics["switch_velocity_jump"] = float(max(jumps))
        metrics["switch_final_error_mm"] = float(max(errors))
        metrics["switch_path_ratio"] = float(np.mean(ratios))
        ctx.log("switch", {"velocity_jump": jumps, "final_error_mm": errors})
        return first, jumps
