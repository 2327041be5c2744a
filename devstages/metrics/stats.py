"""Paired comparisons for claims about controllers: win rate, sign test, bootstrap intervals.

Why paired: two controllers run the *same* movements, and movement-to-movement spread (distance,
posture, nearness to a limit) is much larger than the difference between controllers. Comparing
per movement removes that spread; the sign test then asks only "does A beat B in more movements
than chance would give", which assumes nothing about the distribution of ISJ (heavy-tailed).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
from scipy.stats import binomtest


def sign_test_p(wins: int, losses: int, alternative: str = "greater") -> float:
    """Sign-test p-value of `wins` against `losses` (ties already dropped).

    alternative "greater": H1 = wins are more likely than losses (one-sided); "two-sided" also.
    With no untied pairs there is no evidence: p = 1.
    """
    n = int(wins) + int(losses)
    if n == 0:
        return 1.0
    return float(binomtest(int(wins), n, 0.5, alternative=alternative).pvalue)


def bootstrap_ci(samples, statistic: Callable[[np.ndarray], float], *,
                 rng: np.random.Generator, resamples: int = 2000,
                 level: float = 0.95, vectorized: bool = False) -> tuple[float, float]:
    """Percentile interval of `statistic` over resamples of the rows of `samples` (axis 0).

    Rows are the unit that is resampled (a movement, with all its paired values), so a
    statistic that selects (e.g. the best cell of a grid) is re-selected in every resample.
    `vectorized`: `statistic` takes all resamples at once, shape (resamples, n, ...), and
    returns one value per resample (np.median(x, axis=1)); same numbers, far faster.
    """
    data = np.asarray(samples)
    n = data.shape[0]
    if n == 0:
        return float("nan"), float("nan")
    index = rng.integers(0, n, (resamples, n))
    if vectorized:
        values = np.asarray(statistic(data[index]), dtype=float)
    else:
        values = np.array([statistic(data[row]) for row in index], dtype=float)
    tail = 100.0 * (1.0 - level) / 2.0
    lo, hi = np.nanpercentile(values, [tail, 100.0 - tail])
    return float(lo), float(hi)


def proportion_ci(successes: int, trials: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a proportion."""
    if trials == 0:
        return 0.0, 1.0
    ci = binomtest(int(successes), int(trials)).proportion_ci(confidence_level=level)
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class PairedComparison:
    """A beats B on paired samples: how often, how surely, by how much."""

    n: int                 # pairs
    wins: int              # pairs where A is better
    losses: int            # pairs where B is better
    ties: int
    win_rate: float        # wins / (wins + losses); 0.5 when every pair ties
    p_value: float         # one-sided sign test, H1: A better than B
    median_a: float
    median_b: float
    mean_a: float
    mean_b: float
    median_ratio: float    # median over pairs of a/b (or of a - b when values can be <= 0)
    ratio_ci: tuple[float, float]  # bootstrap interval of that median
    ratio_kind: str        # "ratio" or "difference"

    def to_json(self) -> dict:
        out = asdict(self)
        out["ratio_ci"] = list(self.ratio_ci)
        return out


def paired_compare(a, b, *, lower_is_better: bool = True, rng: np.random.Generator | None = None,
                   resamples: int = 2000, level: float = 0.95,
                   tie_rel: float = 1e-9) -> PairedComparison:
    """Compare A to B pair by pair. Pairs closer than `tie_rel` (relative) are ties."""
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.size} vs {b.size}")
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    rng = rng if rng is not None else np.random.default_rng(0)
    diff = (b - a) if lower_is_better else (a - b)  # > 0: A better
    scale = np.maximum(np.abs(a), np.abs(b))
    tie = np.abs(diff) <= tie_rel * np.maximum(scale, 1e-300)
    wins, losses = int(np.sum((diff > 0) & ~tie)), int(np.sum((diff < 0) & ~tie))
    ties = int(np.sum(tie))
    positive = a.size > 0 and bool(np.all(a > 0) and np.all(b > 0))
    rel = a / b if positive else a - b
    if a.size:
        median_rel = float(np.median(rel))
        ci = bootstrap_ci(rel, lambda x: np.median(x, axis=1), rng=rng, resamples=resamples,
                          level=level, vectorized=True)
    else:
        median_rel, ci = float("nan"), (float("nan"), float("nan"))
    nan = float("nan")
    return PairedComparison(
        n=int(a.size), wins=wins, losses=losses, ties=ties,
        win_rate=wins / (wins + losses) if wins + losses else 0.5,
        p_value=sign_test_p(wins, losses),
        median_a=float(np.median(a)) if a.size else nan,
        median_b=float(np.median(b)) if b.size else nan,
        mean_a=float(np.mean(a)) if a.size else nan, mean_b=float(np.mean(b)) if b.size else nan,
        median_ratio=median_rel, ratio_ci=ci, ratio_kind="ratio" if positive else "difference")


def geometric_mean(values, axis=0) -> np.ndarray:
    """exp(mean(log x)): the average of a positive, scale-spread quantity such as ISJ, so that
    one long movement does not outweigh the others."""
    return np.exp(np.mean(np.log(np.asarray(values, dtype=float)), axis=axis))
