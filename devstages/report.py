"""Plain-text tables for the terminal: the final run table and the stage listing."""

from __future__ import annotations

import json

from devstages.config.dataclass_io import describe_fields
from devstages.config.errors import did_you_mean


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


def _stage_entry(name: str, cls, source) -> dict:
    params = cls.Params()
    entry = {
        "name": name, "summary": cls.summary or (cls.__doc__ or "").strip().split("\n")[0],
        "source": source.origin, "class": source.target_text,
        "requires": list(cls.requires), "provides": list(cls.provides),
        "metrics": list(cls.metric_names(params)),
        "default_gate": {m: dict(b) for m, b in cls.default_gate.items()},
        "retry_keeps_learning": bool(cls.retry_keeps_learning),
        "robot_needs": {k: list(v) for k, v in getattr(cls, "robot_needs", {}).items()},
        "params": describe_fields(cls.Params),
    }
    return entry


def stages_listing(as_json: bool = False, names=()) -> tuple[str, list[str], list[str]]:
    """(listing, errors, warnings): every registered stage (or `names`, registered or
    'module:Class'), each with where it comes from, then the product types. Errors: a name
    that is unknown, does not import or breaks the contract; warnings: an entry point whose
    name another source owns. One line each."""
    from devstages.stages.registry import stage_sources

    sources = stage_sources()
    entries, problems = _stage_entries(names or list(sources), sources)
    shadowed = [f"stage '{name}' of {s.origin} ({s.target_text}) is not used: the name "
                f"belongs to the {s.shadowed_by} one; name it by its class path"
                for name, found in sources.items() for s in found if s.shadowed_by]
    products, product_errors, product_warnings = product_rows() if not names else ([], [], [])
    problems += product_errors
    shadowed += product_warnings
    if as_json:
        return json.dumps(entries, indent=2, default=str), problems, shadowed
    out = [line for e in entries for line in _stage_text(e)]
    if not names:
        out.append(products_text(products))
    return "\n".join(out).rstrip(), problems, shadowed


def _stage_entries(names, sources) -> tuple[list[dict], list[str]]:
    """The listing's entry of each name (an unusable one with its error) and the problems."""
    from devstages.core.plugins import PluginError
    from devstages.stages.registry import resolve_stage

    entries, problems = [], []
    for name in names:
        try:
            cls, source = resolve_stage(name)
        except KeyError:
            problems.append(f"unknown stage '{name}'" + did_you_mean(name, sources))
            continue
        except PluginError as exc:
            problems.append(str(exc) if name in str(exc) else f"stage '{name}': {exc}")
            entries.append({"name": name, "error": str(exc),
                            "source": sources[name][0].origin if name in sources else
                            "module path"})
            continue
        entries.append(_stage_entry(name, cls, source))
    return entries, problems


def _stage_text(e: dict) -> list[str]:
    """One stage's lines in the text listing, a blank line after it."""
    if "error" in e:
        return [f"{e['name']}: NOT USABLE: {e['error']}", ""]
    gate = ", ".join(f"{m} {' '.join(f'{k} {v:g}' for k, v in b.items())}"
                     for m, b in e["default_gate"].items())
    out = [f"{e['name']}: {e['summary']}",
           f"  from: {e['source']} ({e['class']})",
           f"  requires: {', '.join(e['requires']) or '-'}    provides: "
           f"{', '.join(e['provides']) or '-'}",
           f"  metrics: {', '.join(e['metrics'])}",
           f"  default gate: {gate or '-'}",
           "  retry: " + ("keeps learning (an attempt continues from the last one)"
                         if e["retry_keeps_learning"] else
                         "re-measures only (nothing is learned between attempts)"),
           "  robot: " + ("; ".join(f"{k} {', '.join(v)}" for k, v in e["robot_needs"].items())
                          or "-"),
           "  params:"]
    out += [_param_text(p) for p in e["params"]]
    return out + [""]


def _param_text(p: dict) -> str:
    unit = f" [{p['unit']}]" if p["unit"] else ""
    rng = ""
    if p["min"] is not None or p["max"] is not None:
        rng = f" range {p['min'] if p['min'] is not None else ''}.." \
              f"{p['max'] if p['max'] is not None else ''}"
    if p["choices"]:
        rng = f" one of {', '.join(map(str, p['choices']))}"
    return f"    {p['name']}: {p['type']} = {p['default']!r}{unit}{rng}  {p['help']}"


def product_rows() -> tuple[list[dict], list[str], list[str]]:
    """Every registered product type (name, class, source, kind, or error), the errors and the
    warnings (shadowed entry points)."""
    from devstages.core.plugins import PluginError
    from devstages.core.products import product_sources, resolve_product

    rows, problems, warnings = [], [], []
    for name, found in product_sources().items():
        row = {"name": name, "source": found[0].origin, "class": found[0].target_text}
        try:
            cls, _ = resolve_product(name)
            row["kind"] = cls.kind
            row["summary"] = (cls.__doc__ or "").strip().split("\n")[0]
        except PluginError as exc:
            row["error"] = str(exc)
            problems.append(f"product type '{name}': {exc}")
        rows.append(row)
        for s in (s for s in found if s.shadowed_by):
            warnings.append(f"product type '{name}' of {s.origin} ({s.target_text}) is not "
                            f"used: the name belongs to the {s.shadowed_by} one")
    return rows, problems, warnings


def products_text(rows: list[dict]) -> str:
    out = ["product types (their interfaces: docs/products.md):"]
    for row in rows:
        state = f"  NOT USABLE: {row['error']}" if "error" in row else ""
        out.append(f"  {row['name']}: {row['class']}  ({row['source']}){state}")
    return "\n".join(out)
