"""The claims machinery on synthetic controller sets whose ranks, win rates and p-values are known.

No simulation: MovementScores are built by hand, so a broken rule (a claim that cannot fail, a
comparison that is not paired, an edge minimum taken for an interior one) fails here.
"""

import dataclasses
import math

import numpy as np
import pytest

from devstages.control.multimodal import CONTROLLERS
from devstages.metrics.claims import ClaimsTable
from devstages.stages.reaching_study.analysis import Grid, grid_metrics, grid_rows, set_metrics
from devstages.stages.reaching_study.claims import StudyData, evaluate_claims
from devstages.stages.reaching_study.experiment import MovementScore
from devstages.stages.reaching_study.params import ReachingStudyParams

N = 20  # movements per seed
SEEDS = 3
P = ReachingStudyParams(bootstrap_resamples=300, grid_cartesian_influence=(0.1, 1.0, 10.0),
                        grid_rest_influence=(0.0, 0.001))


def _score(**over) -> MovementScore:
    base = dict(isj=1.0, dimensionless_jerk=1e4, joint_isj=10.0, joint_dimensionless_jerk=1e4,
                path_ratio=1.05, final_error_mm=0.5, reach_time_s=3.0, duration_s=5.0,
                capped=0.0, limit_contacts=0.0, distance_m=0.2)
    return MovementScore(**{**base, **over})


def _study(factor: dict, *, spread_sd=1.5, seed=0, grid=None, jumps=(1.3,)) -> StudyData:
    """Each controller's value of every measure = movement spread x its factor (per set)."""
    rng = np.random.default_rng(seed)
    n = N * SEEDS
    scores = {}
    for s in ("centre", "boundary"):
        spread = rng.lognormal(0.0, spread_sd, n)
        for c in CONTROLLERS:
            f = factor.get((c, s), {})
            scores[(c, s)] = [_score(
                isj=spread[i] * f.get("isj", 1.0),
                joint_isj=spread[i] * f.get("joint", 1.0),
                joint_dimensionless_jerk=1e4 * spread[i] * f.get("joint", 1.0),
                path_ratio=1.0 + 0.05 * spread[i] * f.get("path", 1.0),
                final_error_mm=f.get("error", 0.5)) for i in range(n)]
    seeds = {s: np.repeat(np.arange(SEEDS), N) for s in ("centre", "boundary")}
    return StudyData(scores, seeds, grid, list(jumps))


# the seed's ranks, each by a clear margin on every movement
HOLDING = {
    ("cartesian", "boundary"): {"isj": 100.0, "joint": 10.0, "error": 50.0},
    ("angular", "boundary"): {"joint": 0.5, "isj": 3.0},
    ("angular", "centre"): {"path": 2.0},
    ("cartesian", "centre"): {"path": 0.2},
}


def _grid(adaptive_row, mixed_rows, movements=N * SEEDS, seed=0, noise=0.0) -> Grid:
    rng = np.random.default_rng(seed)
    rows = grid_rows(P.grid_rest_influence)
    spread = rng.lognormal(0.0, 1.5, movements)
    table = np.array(list(mixed_rows) + [adaptive_row], dtype=float)  # (rows, kappas)
    isj = table[:, :, None] * spread[None, None, :]
    isj *= rng.lognormal(0.0, noise, isj.shape) if noise else 1.0
    ones = np.ones_like(isj)
    return Grid(P.grid_cartesian_influence, rows, isj, ones, ones,
                np.repeat(np.arange(SEEDS), movements // SEEDS))


GOOD_GRID = dict(adaptive_row=[2.0, 0.5, 3.0], mixed_rows=[[3.0, 1.0, 2.0], [3.0, 1.2, 2.5]])


def _table(**kw) -> ClaimsTable:
    grid = kw.pop("grid", _grid(**GOOD_GRID))
    return evaluate_claims(_study(kw.pop("factor", HOLDING), grid=grid, **kw), P,
                           rng=np.random.default_rng(0))


def _row(table, cid):
    return next(r for r in table.rows if r.id == cid)


def test_every_claim_holds_when_the_seed_is_right():
    table = _table()
    assert table.total == 6 and table.held == 6, table.to_markdown()
    m = table.metrics()
    assert m["claims_total"] == 6 and m["claims_held"] == 6
    assert all(m[f"claim_{r.id}"] == 1.0 for r in table.gated)
    # a clear winner on all 60 paired movements: win rate 1, p = 2^-60 against each rival
    row = _row(table, "cartesian_jerkiest_boundary")
    assert row.value == 1.0
    for comp in row.detail["comparisons"].values():
        assert comp["wins"] == 60 and comp["p_value"] == pytest.approx(2.0 ** -60)
    assert row.detail["per_seed"] == [True, True, True]
    assert row.interval[0] > 0.9  # Clopper-Pearson for 60/60
    # reported rows never count
    assert {r.id for r in table.rows if not r.gated} == {
        "cartesian_bumps_boundary", "angular_smoothest_joints_boundary_raw",
        "angular_smoother_than_cartesian_joints_boundary", "adaptive_at_configured_kappa"}
    assert _row(table, "cartesian_bumps_boundary").value == pytest.approx(50.0)


@pytest.mark.parametrize("cid,factor", [
    ("cartesian_jerkiest_boundary", {("angular", "boundary"): {"isj": 200.0, "joint": 0.5}}),
    ("angular_smoothest_joints_boundary", {("adaptive", "boundary"): {"joint": 0.3}}),
    ("angular_longer_paths_centre", {("cartesian", "centre"): {"path": 3.0}}),
    ("reaches_targets", {("rest", "centre"): {"error": 6.0}}),
])
def test_a_claim_fails_when_one_rival_breaks_it(cid, factor):
    table = _table(factor={**HOLDING, **{k: {**HOLDING.get(k, {}), **v}
                                         for k, v in factor.items()}})
    failing = [r.id for r in table.failing()]
    assert failing == [cid], table.to_markdown()
    assert table.metrics()[f"claim_{cid}"] == 0.0
    assert table.held == table.total - 1


def test_a_mean_won_by_one_outlier_is_not_a_paired_win():
    """Cartesian far jerkier on 2 of 60 movements, a little smoother on the rest: its mean is
    the largest, but it wins 2 of 60 pairs, so the claim must fail."""
    study = _study(HOLDING, grid=_grid(**GOOD_GRID))
    rows = study.scores[("cartesian", "boundary")]
    ang = study.scores[("angular", "boundary")]
    for i, r in enumerate(rows):
        isj = ang[i].isj * (1e4 if i < 2 else 0.9)
        rows[i] = dataclasses.replace(r, isj=isj)
    table = evaluate_claims(study, P, rng=np.random.default_rng(0))
    row = _row(table, "cartesian_jerkiest_boundary")
    assert not row.holds
    assert np.mean([r.isj for r in rows]) > np.mean([r.isj for r in ang])
    assert row.detail["weakest"] == "angular"
    comp = row.detail["comparisons"]["angular"]
    assert (comp["wins"], comp["losses"]) == (2, 58) and row.value == pytest.approx(2 / 60)


def test_a_win_rate_near_chance_is_not_significant():
    """Angular lower than adaptive in 34 of 60 joint-jerk pairs: p = P(X >= 34 | 60) > 0.05."""
    study = _study(HOLDING, grid=_grid(**GOOD_GRID))
    ang = study.scores[("angular", "boundary")]
    ad = study.scores[("adaptive", "boundary")]
    for i in range(60):
        f = 1.1 if i < 34 else 0.9  # adaptive above angular in 34 pairs
        ad[i] = dataclasses.replace(ad[i], joint_dimensionless_jerk=ang[i].joint_dimensionless_jerk * f)
    table = evaluate_claims(study, P, rng=np.random.default_rng(0))
    row = _row(table, "angular_smoothest_joints_boundary")
    comp = row.detail["comparisons"]["adaptive"]
    assert (comp["wins"], comp["losses"]) == (34, 26)
    assert comp["p_value"] == pytest.approx(sum(math.comb(60, k) for k in range(34, 61)) / 2 ** 60)
    assert comp["p_value"] > 0.05 and not row.holds


@pytest.mark.parametrize("grid,holds", [
    (GOOD_GRID, True),
    # adaptive lowest, but at the grid's edge: the minimum is not shown
    (dict(adaptive_row=[0.4, 0.5, 3.0], mixed_rows=[[3.0, 1.0, 2.0], [3.0, 1.2, 2.5]]), False),
    # interior minimum, but a rest row goes lower
    (dict(adaptive_row=[2.0, 0.9, 3.0], mixed_rows=[[3.0, 1.0, 2.0], [3.0, 0.8, 2.5]]), False),
])
def test_the_figure4_claim_needs_the_lowest_minimum_at_an_interior_kappa(grid, holds):
    g = _grid(**grid)
    table = _table(grid=g)
    row = _row(table, "adaptive_lowest_isj_boundary")
    assert row.holds == holds
    m = grid_metrics(g)
    assert m["fig4_adaptive_min_over_mixed_min"] == pytest.approx(row.value)
    assert m["fig4_adaptive_best_kappa"] == P.grid_cartesian_influence[
        int(np.argmin(grid["adaptive_row"]))]
    if holds:
        assert row.interval[1] < 1.0  # every resample keeps the adaptive minimum lower
        assert row.detail["paired"]["wins"] == 60
        assert [q["wins"] for q in row.detail["per_seed"]] == [20, 20, 20]


def test_the_figure4_claim_fails_when_the_winner_is_noise():
    """Adaptive's geometric mean is 2 % lower, but per movement it wins about half the time."""
    g = _grid(adaptive_row=[2.0, 0.98, 3.0], mixed_rows=[[3.0, 1.0, 2.0], [3.0, 1.2, 2.5]],
              noise=0.5)
    row = _row(_table(grid=g), "adaptive_lowest_isj_boundary")
    assert not row.holds
    assert row.interval[0] < 1.0 < row.interval[1]


def test_switch_claim_and_the_table_product_round_trip(tmp_path):
    table = _table(jumps=(1.2, 5.0))
    row = _row(table, "switch_velocity_continuous")
    assert not row.holds and row.value == 5.0 and row.interval == (1.2, 5.0)
    path = table.save(tmp_path / "claims")
    back = ClaimsTable.load(path)
    assert [(r.id, r.holds, r.gated) for r in back.rows] == \
        [(r.id, r.holds, r.gated) for r in table.rows]
    assert back.metrics() == table.metrics()
    md = table.to_markdown()
    assert "**NO**" in md and "paper's words" in md and "Hersch" in md


def test_set_metrics_put_medians_beside_means():
    study = _study(HOLDING)
    m = set_metrics(study.scores, ("centre", "boundary"))
    isj = [r.isj for r in study.scores[("cartesian", "boundary")]]
    assert m["isj_cartesian_boundary"] == pytest.approx(np.mean(isj))
    assert m["isj_median_cartesian_boundary"] == pytest.approx(np.median(isj))
    assert m["movements_capped"] == 0.0


def test_smoother_than_cartesian_is_reported_apart_from_smoothest_of_all():
    """The seed's sentence contrasts angular with Cartesian; 'smoothest of the five' is the
    stronger, gated claim. A mixed controller smoother than angular fails only the latter."""
    factor = {**HOLDING, ("multimodal", "boundary"): {"joint": 0.3}}
    table = _table(factor=factor)
    assert not _row(table, "angular_smoothest_joints_boundary").holds
    contrast = _row(table, "angular_smoother_than_cartesian_joints_boundary")
    assert contrast.holds and not contrast.gated
    assert _row(table, "angular_smoothest_joints_boundary").detail["weakest"] == "multimodal"
