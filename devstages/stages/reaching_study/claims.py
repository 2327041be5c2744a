"""D5.2's claims about its reaching controllers (section 2.4, Figures 3-5), each tested.

Only what D5.2 claims is gated, each stated in its words. Comparisons between controllers
are paired (the same movements), decided by a one-sided sign test at `claim_alpha` against
*each* rival (an intersection-union test), and reported with win rates and bootstrap intervals.
A claim is tested on the movements of all `movement_seeds` draws pooled; whether it also holds
on each draw alone is reported beside it (detail `per_seed`).

Measures, and why:
- "jerky"/"smooth" of whole movements near the boundary: the hand ISJ (D5.2's Figure 4
  measure, which "also penalizes long trajectories") for the Cartesian controller; for the
  angular controller's smoothness *in joint space* (Figure 3 shows joints) the dimensionless
  joint jerk ISJ T^5/D^2, because raw joint ISJ grows with the joint distance travelled and a
  controller that ends at a nearer posture would look smoother for that reason alone. The raw
  joint ISJ is reported beside it.
- Figure 4: cells are geometric means of hand ISJ over the same boundary movements; the
  adaptive row's minimum must lie below every other row's, at an interior kappa, and adaptive at
  its best A must beat the best other cell movement by movement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.control.multimodal import CONTROLLERS
from devstages.metrics.claims import ClaimResult, ClaimsTable, beats_every_rival
from devstages.metrics.stats import bootstrap_ci, paired_compare, proportion_ci
from devstages.stages.reaching_study.analysis import Grid

MIXED = ("multimodal", "rest", "adaptive")

SEED_WORDS = {
    "cartesian_jerkiest_boundary":
        "the purely cartesian controller has a very jerky velocity and acceleration",
    "cartesian_bumps_boundary":
        "avoid that the system bumps into its joint boundaries",
    "angular_smoothest_joints_boundary":
        "while the purely angular controller is very smooth",
    "angular_longer_paths_centre":
        "like the purely cartesian controller in the center of the workspace (thus producing "
        "short hand paths)",
    "adaptive_lowest_isj_boundary":
        "the best controller is the one with adaptive weights (solid diamonds) and "
        "approximately equal base weights",
    "adaptive_at_configured_kappa":
        "the best controller is the one with adaptive weights",
    "switch_velocity_continuous":
        "the speed is guaranteed to be continuous by a sudden change of target location",
    "reaches_targets":
        "the present position will reach the target [...] and stay there",
}


@dataclass
class StudyData:
    """Per-movement scores of the comparison, the grid and the switch trials."""

    scores: dict  # (controller, set) -> list[MovementScore], the same movements per set
    seeds: dict   # set -> (movements,) seed index of each movement
    grid: Grid | None
    switch_jumps: list

    def values(self, controller: str, set_name: str, field: str) -> np.ndarray:
        return np.array([getattr(r, field) for r in self.scores[(controller, set_name)]])

    def subset(self, seed: int) -> "StudyData":
        scores = {(c, s): [r for r, k in zip(rows, self.seeds[s]) if k == seed]
                  for (c, s), rows in self.scores.items()}
        seeds = {s: v[v == seed] for s, v in self.seeds.items()}
        grid = None
        if self.grid is not None:
            keep = self.grid.seeds == seed
            g = self.grid
            grid = Grid(g.kappas, g.rows, g.isj[:, :, keep], g.path_ratio[:, :, keep],
                        g.final_error_mm[:, :, keep], g.seeds[keep])
        return StudyData(scores, seeds, grid, self.switch_jumps)

    @property
    def seed_ids(self) -> list[int]:
        return sorted({int(k) for v in self.seeds.values() for k in v})


def _dominance(data: StudyData, p, *, best: str, set_name: str, field: str,
               lower_is_better: bool, rivals=None, rng) -> tuple[bool, dict, str]:
    values = {c: data.values(c, set_name, field) for c in CONTROLLERS}
    holds, comps, weakest = beats_every_rival(best, values, lower_is_better=lower_is_better,
                                              alpha=p.claim_alpha, rng=rng, rivals=rivals)
    return holds, {r: c.to_json() for r, c in comps.items()}, weakest


def _dominance_row(cid: str, claim: str, data: StudyData, p, rng, *, best, set_name, field,
                   lower_is_better, what, rivals=None) -> ClaimResult:
    holds, comps, weakest = _dominance(data, p, best=best, set_name=set_name, field=field,
                                       lower_is_better=lower_is_better, rivals=rivals, rng=rng)
    w = comps[weakest]
    rate_ci = proportion_ci(w["wins"], w["wins"] + w["losses"])
    per_seed = [_dominance(data.subset(k), p, best=best, set_name=set_name, field=field,
                           lower_is_better=lower_is_better, rivals=rivals, rng=rng)[0]
                for k in data.seed_ids]
    measure = (f"{what} per {set_name} movement (n={w['n']}, {len(data.seed_ids)} seeds): {best} "
               f"{'below' if lower_is_better else 'above'} each rival in > 50 % of paired "
               f"movements, sign test p < {p.claim_alpha:g} against each; value: win rate "
               f"against the weakest rival ({weakest}, p={w['p_value']:.2g}, median ratio "
               f"{w['median_ratio']:.3g} [{w['ratio_ci'][0]:.3g}, {w['ratio_ci'][1]:.3g}]); "
               f"interval: its 95 % Clopper-Pearson interval; holds on "
               f"{sum(per_seed)}/{len(per_seed)} seeds alone")
    return ClaimResult(cid, claim, SEED_WORDS[cid], measure, w["win_rate"], rate_ci, holds,
                       detail={"comparisons": comps, "weakest": weakest, "per_seed": per_seed})


def _grid_claim(grid: Grid, p, rng) -> tuple[bool, dict]:
    cells = grid.cells()
    kappas = grid.kappas
    ad, mixed_rows = grid.adaptive_row, grid.mixed_rows
    ja = int(np.nanargmin(cells[ad]))
    mixed = cells[mixed_rows]
    im, jm = np.unravel_index(np.nanargmin(mixed), mixed.shape)
    row_m = mixed_rows[im]
    ratio = float(cells[ad, ja] / mixed[im, jm])
    interior = 0 < ja < len(kappas) - 1
    comp = paired_compare(grid.isj[ad, ja], grid.isj[row_m, jm], rng=rng)

    def stat(idx: np.ndarray) -> float:
        c = grid.cells(np.asarray(idx, dtype=int))
        return float(np.nanmin(c[ad]) / np.nanmin(c[mixed_rows]))

    ci = bootstrap_ci(np.arange(grid.isj.shape[2]), stat, rng=rng,
                      resamples=p.bootstrap_resamples)
    holds = bool(ratio < 1.0 and interior and comp.win_rate > 0.5
                 and comp.p_value < p.claim_alpha)
    return holds, {"ratio": ratio, "interval": ci, "adaptive_best_kappa": float(kappas[ja]),
                   "interior": interior, "mixed_best_kappa": float(kappas[jm]),
                   "mixed_best_row": grid.rows[row_m][0], "paired": comp.to_json(),
                   "row_minima": {grid.rows[i][0]: {"kappa": float(kappas[int(np.nanargmin(
                       cells[i]))]), "isj": float(np.nanmin(cells[i]))}
                       for i in range(len(grid.rows))}}


def evaluate_claims(data: StudyData, p, *, rng: np.random.Generator) -> ClaimsTable:
    """Every claim of the table, in its order (the bootstrap draws from `rng` in that order)."""
    rows = _cartesian_rows(data, p, rng) + _angular_rows(data, p, rng)
    if data.grid is not None and len(data.grid.kappas) >= 3:
        rows.append(_grid_row(data, p, rng))
    rows.append(_at_kappa_row(data, p, rng))
    if data.switch_jumps:
        rows.append(_switch_row(data, p))
    rows.append(_reaches_row(data, p))
    return ClaimsTable(rows, title="D5.2's reaching claims (section 2.4), tested",
                       notes=notes(p))


def _cartesian_rows(data: StudyData, p, rng) -> list[ClaimResult]:
    """Cartesian near the boundary: the jerkiest, and it stops short at the joint limits."""
    b_set = p.boundary_set
    rows: list[ClaimResult] = []
    rows.append(_dominance_row(
        "cartesian_jerkiest_boundary", "Cartesian is the jerkiest controller near the boundary",
        data, p, rng, best="cartesian", set_name=b_set, field="isj", lower_is_better=False,
        what="hand ISJ (m^2/s^5)"))

    err = data.values("cartesian", b_set, "final_error_mm")
    contacts = data.values("cartesian", b_set, "limit_contacts")
    rows.append(ClaimResult(
        "cartesian_bumps_boundary", "Cartesian bumps into the joint limits and stops short",
        SEED_WORDS["cartesian_bumps_boundary"],
        f"final hand error (mm) of the Cartesian controller, {b_set} set: median (value), "
        f"bootstrap 95 % interval; mean {np.mean(err):.3g}, max {np.max(err):.3g} mm; "
        f"{np.mean(contacts):.3g} limit contacts per movement (angular: "
        f"{np.mean(data.values('angular', b_set, 'limit_contacts')):.3g})",
        float(np.median(err)), bootstrap_ci(err, lambda x: np.median(x, axis=1), rng=rng,
                                            resamples=p.bootstrap_resamples, vectorized=True),
        holds=bool(np.median(err) > p.reach_error_mm), gated=False))
    return rows


def _angular_rows(data: StudyData, p, rng) -> list[ClaimResult]:
    """Angular: the smoothest in joint space near the boundary (dimensionless, raw, against
    Cartesian alone), and longer hand paths than Cartesian in the centre."""
    c_set, b_set = p.centre_set, p.boundary_set
    rows: list[ClaimResult] = []
    rows.append(_dominance_row(
        "angular_smoothest_joints_boundary",
        "angular is the smoothest controller in joint space near the boundary (Figure 3)",
        data, p, rng, best="angular", set_name=b_set, field="joint_dimensionless_jerk",
        lower_is_better=True, what="dimensionless joint jerk ISJ_q T^5 / |q_end - q_start|^2"))
    raw = _dominance_row(
        "angular_smoothest_joints_boundary", "", data, p, rng, best="angular", set_name=b_set,
        field="joint_isj", lower_is_better=True, what="raw joint ISJ (rad^2/s^5)")
    rows.append(ClaimResult(
        "angular_smoothest_joints_boundary_raw",
        "the same on raw joint ISJ (grows with the joint distance travelled)",
        SEED_WORDS["angular_smoothest_joints_boundary"], raw.measure, raw.value, raw.interval,
        raw.holds, gated=False, detail=raw.detail))

    contrast = _dominance_row(
        "angular_smoothest_joints_boundary", "", data, p, rng, best="angular", set_name=b_set,
        field="joint_dimensionless_jerk", lower_is_better=True, rivals=("cartesian",),
        what="dimensionless joint jerk")
    rows.append(ClaimResult(
        "angular_smoother_than_cartesian_joints_boundary",
        "angular smoother than Cartesian in joint space near the boundary (the sentence's "
        "contrast)", SEED_WORDS["cartesian_jerkiest_boundary"] + ", "
        + SEED_WORDS["angular_smoothest_joints_boundary"], contrast.measure, contrast.value,
        contrast.interval, contrast.holds, gated=False, detail=contrast.detail))

    rows.append(_dominance_row(
        "angular_longer_paths_centre",
        "angular has longer hand paths than Cartesian in the centre", data, p, rng,
        best="angular", set_name=c_set, field="path_ratio", lower_is_better=False,
        rivals=("cartesian",), what="hand path / start-to-target distance"))
    return rows


def _grid_row(data: StudyData, p, rng) -> ClaimResult:
    """Adaptive: the lowest hand ISJ of the mixed controllers at an interior kappa (Figure 4),
    over all seeds and each seed alone."""
    holds, d = _grid_claim(data.grid, p, rng)
    per_seed = []
    for k in data.seed_ids:
        _, dk = _grid_claim(data.subset(k).grid, p, rng)
        per_seed.append({"lowest_and_interior": bool(dk["ratio"] < 1.0 and dk["interior"]),
                         "adaptive_best_kappa": dk["adaptive_best_kappa"],
                         "wins": dk["paired"]["wins"], "n": dk["paired"]["n"]})
    pc = d["paired"]
    seed_text = ", ".join(f"{q['wins']}/{q['n']}" for q in per_seed)
    return ClaimResult(
        "adaptive_lowest_isj_boundary",
        "adaptive: lowest hand ISJ of the mixed controllers at the boundary, at an interior "
        "kappa (Figure 4)", SEED_WORDS["adaptive_lowest_isj_boundary"],
        f"Figure 4 cells: geometric-mean hand ISJ of the same {data.grid.isj.shape[2]} "
        f"boundary movements; value: adaptive row minimum (A={d['adaptive_best_kappa']:g}) "
        f"over the lowest other cell ({d['mixed_best_row']}, kappa={d['mixed_best_kappa']:g})"
        f"; holds if < 1, at an interior kappa (kappa grid {list(data.grid.kappas)}), and "
        f"adaptive wins the paired movements there with sign test p < {p.claim_alpha:g} "
        f"(win rate {pc['win_rate']:.2f}, p={pc['p_value']:.2g}); interval: bootstrap over "
        f"movements, minima re-selected in each resample; each seed alone: adaptive lowest "
        f"at an interior kappa on {sum(q['lowest_and_interior'] for q in per_seed)}/"
        f"{len(per_seed)}, paired wins {seed_text}",
        d["ratio"], d["interval"], holds, detail={**d, "per_seed": per_seed})


def _at_kappa_row(data: StudyData, p, rng) -> ClaimResult:
    """Adaptive below the other mixed controllers at the configured kappa (not gated)."""
    b_set = p.boundary_set
    at_kappa = _dominance_row(
        "adaptive_at_configured_kappa",
        f"adaptive below the other mixed controllers at the configured kappa = A = "
        f"{p.cartesian_influence:g}, rho = {p.rest_influence:g}", data, p, rng,
        best="adaptive", set_name=b_set, field="isj", lower_is_better=True,
        rivals=("multimodal", "rest"), what="hand ISJ (m^2/s^5)")
    return ClaimResult(at_kappa.id, at_kappa.claim, at_kappa.seed_words, at_kappa.measure,
                       at_kappa.value, at_kappa.interval, at_kappa.holds, gated=False,
                       detail=at_kappa.detail)


def _switch_row(data: StudyData, p) -> ClaimResult:
    """Joint velocity continuous at a target switch (Figure 5), the worst switch trial."""
    jumps = np.asarray(data.switch_jumps, dtype=float)
    return ClaimResult(
        "switch_velocity_continuous",
        "joint velocity continuous at a target switch (Figure 5)",
        SEED_WORDS["switch_velocity_continuous"],
        f"largest one-step joint-velocity change at the switch over the largest change "
        f"elsewhere in the movement, worst of {jumps.size} switch trials ({p.switch_controller}"
        f"); holds if <= {p.switch_jump_max:g} (a velocity step gives > 10); interval: "
        f"[best, worst] trial", float(jumps.max()), (float(jumps.min()), float(jumps.max())),
        bool(jumps.max() <= p.switch_jump_max))


def _reaches_row(data: StudyData, p) -> ClaimResult:
    """Every controller but Cartesian at the boundary reaches its target: the lowest share."""
    c_set, b_set = p.centre_set, p.boundary_set
    shares, worst, worst_k, worst_n = {}, None, 0, 0
    for s in (c_set, b_set):
        for c in CONTROLLERS:
            if c == "cartesian" and s == b_set:
                continue
            e = data.values(c, s, "final_error_mm")
            k = int(np.sum(e <= p.reach_error_mm))
            shares[f"{c}/{s}"] = k / e.size
            if worst is None or k / e.size < shares[worst]:
                worst, worst_k, worst_n = f"{c}/{s}", k, e.size
    return ClaimResult(
        "reaches_targets",
        f"every controller except Cartesian at the boundary reaches its target within "
        f"{p.reach_error_mm:g} mm", SEED_WORDS["reaches_targets"],
        f"share of movements whose settled hand is within {p.reach_error_mm:g} mm of the target, "
        f"for each controller and set except Cartesian/{b_set}; holds if every share >= "
        f"{p.reach_share:g}; value: the lowest share ({worst}); interval: its 95 % "
        f"Clopper-Pearson interval", shares[worst], proportion_ci(worst_k, worst_n),
        bool(min(shares.values()) >= p.reach_share), detail={"shares": shares})


def notes(p) -> tuple[str, ...]:
    levers = p.levers_m
    mapping = ("kappa maps to Hersch's published weights as kappa_i = 100 L_i / m: his joint "
               "inverse weights 0.1/(l1+l2) and 0.1/l2 (mm) against Cartesian 1 are, in this "
               "study's SI weights W^theta = L^2, W^x = kappa, kappa = 100 L_i")
    if levers is not None:
        mapping += (" = " + ", ".join(f"{100 * l:.3g}" for l in levers) + " per joint")
    return (
        mapping + "; A of eq. 5 maps the same way (it scales the same ratio).",
        "The rest weight rho and the adaptive amplitude A were swept over the Figure 4 grid "
        f"(rho in {list(p.grid_rest_influence)}, A = kappa in {list(p.grid_cartesian_influence)})"
        f", not chosen; the five-controller comparison uses kappa = A = "
        f"{p.cartesian_influence:g} and rho = {p.rest_influence:g} from the config.",
        f"A movement ends when the simulated hand has moved slower than "
        f"{1000 * p.settle_speed_m_s:g} mm/s for {p.settle_hold_s:g} s (cap {p.max_steps} "
        "control steps, counted in movements_capped); nothing is padded.",
        f"Paired claims: one-sided sign test at {p.claim_alpha:g} against each rival "
        "(intersection-union), on all seeds' movements pooled.",
    )

