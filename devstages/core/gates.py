"""A stage's gate judged on its metrics: used when a stage ends and when a resumed run re-judges
what an earlier run stored."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # a stage entry of the config; gates need only its `gate`
    from devstages.config.model import StageEntry


def json_number(value: float) -> float | None:
    """A metric as JSON holds it: NaN and infinities become null."""
    return value if isinstance(value, (int, float)) and math.isfinite(value) else None


def evaluate_gate(entry: StageEntry, metrics: dict[str, float]) -> tuple[bool, dict, list[str]]:
    """(passed, per-metric detail, failure texts)."""
    detail, failures = {}, []
    for metric, bound in entry.gate.items():
        value = metrics.get(metric, float("nan"))
        ok = bound.holds(value)
        detail[metric] = {"value": json_number(value), "min": bound.min, "max": bound.max,
                          "passed": ok}
        if not ok:
            failures.append(f"{metric} = {value:.4g}, needs {bound.describe()}")
    return not failures, detail, failures
