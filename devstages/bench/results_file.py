"""The bench's results file (docs/results.json): every figure it measured, grouped under the
command that measures it again, each gate metric and claim with its spread over seeds.

A group: {"command", "measure" (what `--compare` re-runs: a curriculum's config and seeds, or an
area and the curricula it runs), "figures", "claims", "floors"}. A figure: {"kind": "gate" (judged
by its gate's direction) or "reported" (timing and counts: shown, never judged), "value" (at the
config's seed), "median", "min", "max", "seeds", "values" (per seed, null for not a number),
"n", "gate" ({"min": x} and/or {"max": y}), "worse" ("lower", "higher" or "either"),
"command"}. A claim: the same spread of its measured value, and "holds" per seed.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

FORMAT = "devstages-bench-results"
VERSION = 1
# float noise only: same config and seed give the same metrics, so no wider margin is needed
TOLERANCE = {"relative": 1e-6, "absolute": 1e-9}


def spread(seeds: list[int], values: list[float | None], own_seed: int | None = None) -> dict:
    """value (at own_seed, default the first), median, min, max over the finite values."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    own = seeds.index(own_seed) if own_seed in seeds else (0 if own_seed is None else None)
    return {"value": values[own] if own is not None and values else None,
            "median": statistics.median(finite) if finite else None,
            "min": min(finite) if finite else None, "max": max(finite) if finite else None,
            "seeds": list(seeds), "values": list(values), "n": len(values)}


def worse_direction(gate: dict) -> str:
    if "min" in gate and "max" in gate:
        return "either"
    return "lower" if "min" in gate else "higher"


def _number(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _per_seed(runs, pick) -> dict[str, dict]:
    """{figure name: {"seeds": [...], "values": [...], **extra}} over the runs, in run order."""
    out: dict[str, dict] = {}
    for run in runs:
        for name, value, extra in pick(run):
            entry = out.setdefault(name, {"seeds": [], "values": [], **extra})
            entry["seeds"].append(run.seed)
            entry["values"].append(value)
            if "holds" in extra:
                entry.setdefault("holds_per_seed", []).append(extra["holds"])
    return out


def _gate_metrics(name: str):
    def pick(run):
        if run.summary is None:
            return
        yield f"{name}_passed", float(bool(run.summary.get("passed"))), {"gate": {"min": 1.0}}
        for record in run.summary.get("stages", []):
            for metric, detail in (record.get("gate") or {}).items():
                gate = {k: detail[k] for k in ("min", "max") if detail.get(k) is not None}
                yield (f"{name}_stage_{record['name']}_{metric}", _number(detail.get("value")),
                       {"gate": gate})
    return pick


def _claims(name: str):
    def pick(run):
        for label, table in run.claims.items():
            for row in table.get("rows", []):
                if row.get("gated", True):
                    yield (f"{name}_stage_{label}_claim_{row['id']}", _number(row.get("value")),
                           {"claim": row.get("claim", ""), "holds": bool(row.get("holds"))})
    return pick


def curriculum_entries(result, command: str) -> tuple[dict, dict, dict]:
    """(figures, claims, floor) of a CurriculumRuns."""
    from devstages.bench.floor import floor_rows
    from devstages.bench.timing import floor_figures

    own_seed = result.seeds[0]
    figures: dict[str, dict] = {}
    for name, entry in _per_seed(result.runs, _gate_metrics(result.name)).items():
        figures[name] = {"kind": "gate", **spread(entry["seeds"], entry["values"], own_seed),
                         "gate": entry["gate"], "worse": worse_direction(entry["gate"]),
                         "command": command}
    own = result.runs[0].summary or {}
    rows = floor_rows(own, result.costs)
    timing = {**result.timing, **floor_figures(result.name, result.costs)}
    for name, value in timing.items():
        figures.setdefault(name, reported(value, result.seeds[0], command))
    claims = {}
    for name, entry in _per_seed(result.runs, _claims(result.name)).items():
        claims[name] = {"claim": entry["claim"],
                        **spread(entry["seeds"], entry["values"], own_seed),
                        "holds": entry["holds_per_seed"], "command": command}
    floor = {"config": result.name, "seed": result.seeds[0], **(result.costs or {}),
             "stages": rows}
    return figures, claims, floor


def reported(value: float, seed: int | None, command: str) -> dict:
    return {"kind": "reported", **spread([] if seed is None else [seed], [_number(value)]),
            "command": command}


def new_group(command: str, measure: dict) -> dict:
    return {"command": command, "measure": measure, "figures": {}, "claims": {}, "floors": []}


def add_curriculum(group: dict, result) -> None:
    figures, claims, floor = curriculum_entries(result, group["command"])
    group["figures"].update(figures)
    group["claims"].update(claims)
    if floor["stages"] and result.costs:
        group["floors"].append(floor)


def document(groups: list[dict], machine: dict, commit: str, date_utc: str,
             invocation: str) -> dict:
    return {"format": FORMAT, "version": VERSION, "invocation": invocation, "commit": commit,
            "date_utc": date_utc, "machine": machine, "tolerance": TOLERANCE, "groups": groups}


def save(path: Path, data: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    return path
