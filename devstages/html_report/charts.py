"""The report's own charts, drawn as SVG by hand: each gated metric of a stage per attempt
against its bound. A few shapes per panel need no plotting library (matplotlib took ~1 s a
figure on a loaded laptop, at the end of every run) and stay sharp at any zoom."""

from __future__ import annotations

import math
from html import escape

PANEL_W, PANEL_H = 230, 160
PLOT = (46, 26, 216, 126)  # left, top, right, bottom of the plotting area in a panel (px)
PASS_COLOUR, FAIL_COLOUR = "#1e8e3e", "#c5221f"


def _number(v) -> float:
    """A stored metric (a number, or "nan", "inf", "-inf") as a float."""
    if v in ("nan", "inf", "-inf"):
        return float(v)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def _panel(metric: str, bound: dict, points: list[tuple[int, float, bool]], x0: int) -> str:
    left, top, right, bottom = PLOT
    lo, hi = _number(bound.get("min")), _number(bound.get("max"))
    values = [v for _, v, _ in points if math.isfinite(v)]
    span = values + [b for b in (lo, hi) if math.isfinite(b)] or [0.0, 1.0]
    pad = (max(span) - min(span)) * 0.25 or abs(span[0]) * 0.25 or 1.0
    y_min, y_max = min(span) - pad, max(span) + pad
    attempts = [a for a, _, _ in points] or [1]
    a_min, a_max = min(attempts) - 0.5, max(attempts) + 0.5

    def px(a: float, v: float) -> tuple[float, float]:
        x = left + (a - a_min) / (a_max - a_min) * (right - left)
        y = bottom - (v - y_min) / (y_max - y_min) * (bottom - top)
        return x0 + x, y

    out = [f'<rect x="{x0 + left}" y="{top}" width="{right - left}" height="{bottom - top}" '
           'fill="#fff" stroke="#9aa0a6"/>',
           f'<text x="{x0 + PANEL_W / 2}" y="14" font-size="11" text-anchor="middle">'
           f"{escape(metric)}</text>"]
    for b, failing_below in ((lo, True), (hi, False)):
        if not math.isfinite(b):
            continue
        _, yb = px(a_min, b)
        y0, y1 = (yb, bottom) if failing_below else (top, yb)
        out.append(f'<rect x="{x0 + left}" y="{y0:.1f}" width="{right - left}" '
                   f'height="{max(y1 - y0, 0):.1f}" fill="{FAIL_COLOUR}" fill-opacity="0.08"/>')
        out.append(f'<line x1="{x0 + left}" x2="{x0 + right}" y1="{yb:.1f}" y2="{yb:.1f}" '
                   'stroke="#202124" stroke-dasharray="4 3"/>')
        out.append(f'<text x="{x0 + right - 2}" y="{yb - 3:.1f}" font-size="9" '
                   f'text-anchor="end">{"min" if failing_below else "max"} {_fmt(b)}</text>')
    for v in (y_min + pad, (y_min + y_max) / 2, y_max - pad):
        _, y = px(a_min, v)
        out.append(f'<text x="{x0 + left - 4}" y="{y + 3:.1f}" font-size="9" '
                   f'text-anchor="end">{_fmt(v)}</text>')
    line = [px(a, v) for a, v, _ in points if math.isfinite(v)]
    if len(line) > 1:
        out.append('<polyline fill="none" stroke="#9aa0a6" points="'
                   + " ".join(f"{x:.1f},{y:.1f}" for x, y in line) + '"/>')
    for a, v, ok in points:
        x, _ = px(a, 0.0)
        out.append(f'<text x="{x:.1f}" y="{bottom + 13}" font-size="9" text-anchor="middle">'
                   f"{a}</text>")
        if math.isfinite(v):
            _, y = px(a, v)
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="4.5" '
                       f'fill="{PASS_COLOUR if ok else FAIL_COLOUR}"/>')
        else:
            out.append(f'<text x="{x:.1f}" y="{bottom - 6}" font-size="10" fill="{FAIL_COLOUR}" '
                       'text-anchor="middle">nan</text>')
    out.append(f'<text x="{x0 + (left + right) / 2}" y="{PANEL_H - 4}" font-size="9" '
               'text-anchor="middle" fill="#5f6368">attempt</text>')
    return "".join(out)


def gate_chart(stage: dict) -> bytes | None:
    """SVG: one panel per gated metric, its value at every attempt (green passed, red failed),
    the gate's min/max dashed with the failing side shaded. None without a gate."""
    gate = stage.get("gate") or {}
    if not gate:
        return None
    history = stage.get("attempt_history") or [{"attempt": stage.get("attempts") or 1,
                                                 "gate": gate}]
    panels = []
    for i, (metric, bound) in enumerate(gate.items()):
        points = []
        for n, h in enumerate(history, start=1):
            detail = (h.get("gate") or {}).get(metric, {})
            points.append((int(h.get("attempt") or n), _number(detail.get("value")),
                           bool(detail.get("passed"))))
        panels.append(_panel(metric, bound, points, i * PANEL_W))
    width = PANEL_W * len(panels)
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{PANEL_H}" '
            f'viewBox="0 0 {width} {PANEL_H}" font-family="sans-serif">'
            + "".join(panels) + "</svg>").encode()
