"""A stage's gate judged on its metrics: used when a stage ends and when a resumed run re-judges
what an earlier run stored. Also the one JSON form of a metric value that every reader reads
back: a finite number as itself, NaN and the infinities as the strings "nan", "inf", "-inf"
(JSON has no such numbers)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # a stage entry of the config; gates need only its `gate`
    from devstages.config.model import StageEntry

NONFINITE_TEXTS = ("nan", "inf", "-inf")


def json_metric(value: float) -> float | str:
    """A metric as summary.json and the log's events hold it: "nan", "inf" or "-inf" when it is
    not a finite number."""
    value = float(value)
    if math.isfinite(value):
        return value
    return "nan" if value != value else ("inf" if value > 0 else "-inf")


def metric_value(stored: Any) -> float:
    """The inverse of json_metric, for readers: a stored number, "nan"/"inf"/"-inf", or null
    (how older summaries stored every non-finite value) as a float; anything else is NaN."""
    if isinstance(stored, bool):
        return float("nan")
    if isinstance(stored, (int, float)):
        return float(stored)
    if isinstance(stored, str) and stored in NONFINITE_TEXTS:
        return float(stored)
    return float("nan")


def is_metric(stored: Any) -> bool:
    """A value json_metric writes (or null): what a reader accepts as a stored metric."""
    return stored is None or (isinstance(stored, (int, float)) and not isinstance(stored, bool)) \
        or stored in NONFINITE_TEXTS


def evaluate_gate(entry: StageEntry, metrics: dict[str, float]) -> tuple[bool, dict, list[str]]:
    """(passed, per-metric detail, failure texts). A metric that is not a finite number fails
    its gate whatever the bound: -inf would pass a `max`, +inf a `min`, NaN compares false."""
    detail, failures = {}, []
    for metric, bound in entry.gate.items():
        value = float(metrics.get(metric, float("nan")))
        finite = math.isfinite(value)
        ok = finite and bound.holds(value)
        detail[metric] = {"value": json_metric(value), "min": bound.min, "max": bound.max,
                          "passed": ok}
        if not finite:
            failures.append(f"{metric} = {json_metric(value)}, not a finite number (needs "
                            f"{bound.describe()})")
        elif not ok:
            failures.append(f"{metric} = {value:.4g}, needs {bound.describe()}")
    return not failures, detail, failures
