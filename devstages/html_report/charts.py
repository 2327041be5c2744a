"""The report's own charts: each gated metric of a stage, per attempt, against its bound."""

from __future__ import annotations

import io
import math


def _number(v) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def gate_chart(stage: dict) -> bytes | None:
    """PNG: one panel per gated metric, its value at every attempt (green passed, red failed),
    the gate's min/max as dashed lines with the failing side shaded. None without a gate."""
    history = stage.get("attempt_history") or []
    gate = stage.get("gate") or {}
    if not gate:
        return None
    if not history:
        history = [{"attempt": stage.get("attempts") or 1, "gate": gate}]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = list(gate)
    cols = min(len(metrics), 4)
    rows = math.ceil(len(metrics) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.9 * cols, 2.3 * rows), squeeze=False)
    for ax in axes.flat[len(metrics):]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, metrics):
        xs, ys, colours = [], [], []
        for h in history:
            detail = (h.get("gate") or {}).get(metric, {})
            xs.append(h.get("attempt", len(xs) + 1))
            ys.append(_number(detail.get("value")))
            colours.append("tab:green" if detail.get("passed") else "tab:red")
        finite = [y for y in ys if math.isfinite(y)]
        bound = gate[metric]
        lo, hi = _number(bound.get("min")), _number(bound.get("max"))
        span = [v for v in finite + [lo, hi] if math.isfinite(v)] or [0.0, 1.0]
        pad = (max(span) - min(span)) * 0.25 or abs(span[0]) * 0.25 or 1.0
        bottom, top = min(span) - pad, max(span) + pad
        ax.plot(xs, ys, color="0.6", lw=1, zorder=1)
        ax.scatter(xs, ys, c=colours, s=36, zorder=2)
        for x, y in zip(xs, ys):
            if not math.isfinite(y):
                ax.annotate("nan", (x, bottom + pad * 0.3), ha="center", color="tab:red")
        if math.isfinite(lo):
            ax.axhline(lo, ls="--", color="k", lw=1)
            ax.axhspan(bottom, lo, color="tab:red", alpha=0.08)
        if math.isfinite(hi):
            ax.axhline(hi, ls="--", color="k", lw=1)
            ax.axhspan(hi, top, color="tab:red", alpha=0.08)
        ax.set_ylim(bottom, top)
        ax.set_xlim(min(xs) - 0.5, max(xs) + 0.5)
        ax.set_xticks(xs)
        ax.set_xlabel("attempt", fontsize=8)
        ax.set_title(metric, fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{stage.get('name')}: gate", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return buf.getvalue()
