"""Plain-text tables for the terminal: the final run table and the stage listing."""

from __future__ import annotations

import json

from devstages.config.dataclass_io import describe_fields
from devstages.stages.registry import STAGES, stage_class


def _value(v) -> str:
    if v is None:
        return "nan"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def final_table(summary: dict) -> str:
    """One row per stage: verdict, attempts, wall time, each gated metric against its bound."""
    rows = [("stage", "result", "attempts", "wall_s", "gate")]
    for s in summary["stages"]:
        gate = []
        for metric, d in s.get("gate", {}).items():
            bound = " ".join(f"{k} {d[k]:g}" for k in ("min", "max") if d.get(k) is not None)
            gate.append(f"{metric}={_value(d.get('value'))} ({bound})")
        verdict = "passed" if s["passed"] else "FAILED"
        if s.get("resumed"):
            verdict += " (earlier)"
        rows.append((s["name"], verdict, str(s["attempts"]), f"{s['wall_s']:.1f}",
                     "; ".join(gate) or "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]
    verdict = "PASSED" if summary["passed"] else summary.get("status", "failed").upper()
    lines.append(f"{summary['config']} (seed {summary['seed']}): {verdict} in "
                 f"{summary['wall_s']:.1f} s")
    return "\n".join(lines)


def stages_listing(as_json: bool = False) -> str:
    entries = []
    for name in STAGES:
        cls = stage_class(name)
        params = cls.Params()
        entries.append({
            "name": name, "summary": cls.summary or (cls.__doc__ or "").strip().split("\n")[0],
            "requires": list(cls.requires), "provides": list(cls.provides),
            "metrics": list(cls.metric_names(params)),
            "default_gate": {m: dict(b) for m, b in cls.default_gate.items()},
            "retry_keeps_learning": bool(cls.retry_keeps_learning),
            "params": describe_fields(cls.Params),
        })
    if as_json:
        return json.dumps(entries, indent=2, default=str)
    out = []
    for e in entries:
        out.append(f"{e['name']}: {e['summary']}")
        out.append(f"  requires: {', '.join(e['requires']) or '-'}    provides: "
                   f"{', '.join(e['provides']) or '-'}")
        out.append(f"  metrics: {', '.join(e['metrics'])}")
        gate = ", ".join(f"{m} {' '.join(f'{k} {v:g}' for k, v in b.items())}"
                         for m, b in e["default_gate"].items())
        out.append(f"  default gate: {gate or '-'}")
        out.append("  retry: " + ("keeps learning (an attempt continues from the last one)"
                                  if e["retry_keeps_learning"] else
                                  "re-measures only (nothing is learned between attempts)"))
        out.append("  params:")
        for p in e["params"]:
            unit = f" [{p['unit']}]" if p["unit"] else ""
            rng = ""
            if p["min"] is not None or p["max"] is not None:
                rng = f" range {p['min'] if p['min'] is not None else ''}.." \
                      f"{p['max'] if p['max'] is not None else ''}"
            if p["choices"]:
                rng = f" one of {', '.join(map(str, p['choices']))}"
            out.append(f"    {p['name']}: {p['type']} = {p['default']!r}{unit}{rng}  "
                       f"{p['help']}")
        out.append("")
    return "\n".join(out).rstrip()
