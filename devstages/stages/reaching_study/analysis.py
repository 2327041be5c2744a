"""From per-movement scores to the study's metrics: per controller and set, and the Figure 4 grid.

Means sit beside medians (ISJ is heavy-tailed: one movement that grazes a limit can outweigh
the rest). The Figure 4 cell value is the geometric mean of hand ISJ over the cell's movements
(the same movements in every cell), so each movement counts alike whatever its length.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.control.multimodal import CONTROLLERS
from devstages.metrics.stats import geometric_mean
from devstages.stages.reaching_study.experiment import MovementScore

# (metric prefix, MovementScore field, reduction); metric name: <prefix>_<controller>_<set>
SET_METRICS = (
    ("isj", "isj", "mean"), ("isj_median", "isj", "median"),
    ("djerk", "dimensionless_jerk", "mean"), ("djerk_median", "dimensionless_jerk", "median"),
    ("joint_isj_median", "joint_isj", "median"),
    ("joint_djerk_median", "joint_dimensionless_jerk", "median"),
    ("path_ratio", "path_ratio", "mean"), ("path_ratio_median", "path_ratio", "median"),
    ("final_error_mm", "final_error_mm", "mean"),
    ("final_error_mm_median", "final_error_mm", "median"),
    ("final_error_mm_max", "final_error_mm", "max"),
    ("reach_time_s_median", "reach_time_s", "median"),
    ("duration_s", "duration_s", "mean"), ("capped_fraction", "capped", "mean"),
    ("limit_contacts", "limit_contacts", "mean"),
)
METRIC_HELP = {
    "isj_<controller>_<set>": "mean integral of squared hand jerk (m^2/s^5), movement to settled",
    "isj_median_<controller>_<set>": "median of the same",
    "djerk_<controller>_<set>": "mean dimensionless jerk ISJ T^5/D^2 (720 = minimum jerk; T to "
                                "within tolerance_m, D start-to-target)",
    "djerk_median_<controller>_<set>": "median of the same",
    "joint_isj_median_<controller>_<set>": "median joint ISJ (rad^2/s^5, summed over joints)",
    "joint_djerk_median_<controller>_<set>": "median joint dimensionless jerk (D: joint distance)",
    "path_ratio_<controller>_<set>": "mean hand path / start-to-TARGET distance",
    "path_ratio_median_<controller>_<set>": "median of the same",
    "final_error_mm_<controller>_<set>": "mean hand-target distance when settled (mm)",
    "final_error_mm_median_<controller>_<set>": "median of the same",
    "final_error_mm_max_<controller>_<set>": "largest of the same",
    "reach_time_s_median_<controller>_<set>": "median time to within tolerance_m (a movement "
                                              "that never gets there counts its whole duration)",
    "duration_s_<controller>_<set>": "mean time from onset until the hand settled (or the cap)",
    "capped_fraction_<controller>_<set>": "share of movements stopped by max_steps, not settling",
    "limit_contacts_<controller>_<set>": "entries into a joint-limit band per movement",
    "movements_capped": "movements of the comparison stopped by the cap (all sets, controllers)",
    "fig4_<row>_best_kappa": "Figure 4: kappa (A for adaptive) of the row's lowest cell",
    "fig4_<row>_min_isj": "Figure 4: the row's lowest cell (geometric-mean hand ISJ)",
    "fig4_mixed_best_kappa / _rho": "Figure 4: the lowest cell of the non-adaptive rows",
    "fig4_adaptive_min_over_mixed_min": "adaptive row minimum / lowest non-adaptive cell",
    "switch_velocity_jump": "largest one-step joint-velocity change at a target switch over the "
                            "largest change elsewhere in the same movement (max over trials)",
    "switch_final_error_mm": "largest final error after a switch",
    "claims_total / claims_held": "gated claims of D5.2 tested / holding (see claims table)",
    "claim_<id>": "1 if the claim holds, 0 if not",
}


def reduce(values, how: str) -> float:
    arr = np.asarray(values, dtype=float)
    arr = arr[np.isfinite(arr)]
    if arr.size == 0:
        return float("nan")
    return float({"mean": np.mean, "median": np.median, "max": np.max}[how](arr))


def _field(r: MovementScore, fld: str) -> float:
    if fld == "reach_time_s" and not np.isfinite(r.reach_time_s):
        return r.duration_s  # censored: never within tolerance, counted as its whole duration
    return getattr(r, fld)


def set_metrics(scores: dict[tuple[str, str], list[MovementScore]],
                set_names) -> dict[str, float]:
    out: dict[str, float] = {}
    capped = 0.0
    for s in set_names:
        for c in CONTROLLERS:
            rows = scores[(c, s)]
            for prefix, fld, how in SET_METRICS:
                out[f"{prefix}_{c}_{s}"] = reduce([_field(r, fld) for r in rows], how)
            capped += sum(r.capped for r in rows)
    out["movements_capped"] = capped
    return out


def set_metric_names(set_names) -> list[str]:
    return [f"{prefix}_{c}_{s}" for s in set_names for c in CONTROLLERS
            for prefix, _, _ in SET_METRICS] + ["movements_capped"]


@dataclass
class Grid:
    """Figure 4: hand ISJ of the same boundary movements over kappa (columns) x rows."""

    kappas: tuple[float, ...]
    rows: list[tuple[str, str, float]]  # (label, controller, rho)
    isj: np.ndarray                      # (rows, kappas, movements)
    path_ratio: np.ndarray               # (rows, kappas, movements)
    final_error_mm: np.ndarray           # (rows, kappas, movements)
    seeds: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # (movements,)

    @property
    def adaptive_row(self) -> int:
        return next(i for i, r in enumerate(self.rows) if r[1] == "adaptive")

    @property
    def mixed_rows(self) -> list[int]:
        return [i for i, r in enumerate(self.rows) if r[1] != "adaptive"]

    def cells(self, movements=None) -> np.ndarray:
        """(rows, kappas) geometric-mean hand ISJ over the chosen movements (default all)."""
        isj = self.isj if movements is None else self.isj[:, :, movements]
        return geometric_mean(isj, axis=2)


def grid_rows(rest_influences) -> list[tuple[str, str, float]]:
    rows = [(f"rest rho={r:g}" if r > 0 else "multimodal (rho=0)",
             "rest" if r > 0 else "multimodal", float(r)) for r in rest_influences]
    return rows + [("adaptive (A = kappa)", "adaptive", 0.0)]


def row_key(label: str) -> str:
    """A metric-safe name for a grid row."""
    if label.startswith("multimodal"):
        return "multimodal"
    if label.startswith("adaptive"):
        return "adaptive"
    return "rest_rho_" + label.split("=")[1].replace(".", "p").replace("-", "m")


def grid_metrics(grid: Grid) -> dict[str, float]:
    cells = grid.cells()
    out = {}
    for i, (label, _, _) in enumerate(grid.rows):
        j = int(np.nanargmin(cells[i]))
        out[f"fig4_{row_key(label)}_best_kappa"] = float(grid.kappas[j])
        out[f"fig4_{row_key(label)}_min_isj"] = float(cells[i, j])
    mixed = cells[grid.mixed_rows]
    i, j = np.unravel_index(np.nanargmin(mixed), mixed.shape)
    out["fig4_mixed_best_kappa"] = float(grid.kappas[j])
    out["fig4_mixed_best_rho"] = float(grid.rows[grid.mixed_rows[i]][2])
    out["fig4_adaptive_min_over_mixed_min"] = float(np.nanmin(cells[grid.adaptive_row])
                                                    / mixed[i, j])
    return out


def grid_metric_names(rest_influences) -> list[str]:
    names = []
    for label, _, _ in grid_rows(rest_influences):
        names += [f"fig4_{row_key(label)}_best_kappa", f"fig4_{row_key(label)}_min_isj"]
    return names + ["fig4_mixed_best_kappa", "fig4_mixed_best_rho",
                    "fig4_adaptive_min_over_mixed_min"]
