"""The report's HTML: inline CSS, plots as base64 data URLs (the stages' PNGs, our SVG gate charts),
no script, no network."""

from __future__ import annotations

import base64
import json
from html import escape

from devstages.html_report.charts import gate_chart
from devstages.html_report.load import RunData, SweepData

MAX_TIMELINE_ROWS = 3000

CSS = """
body{font:14px/1.45 system-ui,-apple-system,'Segoe UI',sans-serif;margin:0;color:#1d2329;
background:#f6f7f9}
main{max-width:1200px;margin:0 auto;padding:16px 24px 48px}
h1{font-size:22px;margin:8px 0 4px}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid
#d5d9de;padding-bottom:4px}h3{font-size:15px;margin:18px 0 6px}
table{border-collapse:collapse;background:#fff;margin:6px 0 12px;font-size:13px}
th,td{border:1px solid #d5d9de;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#eef0f3}td.num{text-align:right;font-variant-numeric:tabular-nums}
.pass{color:#136f2b;font-weight:600}.fail{color:#b3261e;font-weight:600}
tr.row-fail td{background:#fdecea}tr.row-pass td.verdict{background:#e8f5ec}
.badge{display:inline-block;padding:2px 10px;border-radius:10px;color:#fff;font-weight:600}
.badge.pass{background:#1e8e3e}.badge.fail{background:#c5221f}.badge.other{background:#80868b}
.meta{color:#5f6368}pre{background:#fff;border:1px solid #d5d9de;padding:8px;overflow:auto;
max-height:480px;font-size:12px}
figure{display:inline-block;margin:6px 12px 6px 0;background:#fff;border:1px solid #d5d9de;
padding:6px}figure img{max-width:100%;display:block}figcaption{font-size:12px;color:#5f6368}
section.stage{background:#fff;border:1px solid #d5d9de;border-radius:6px;padding:4px 16px 12px;
margin:12px 0}details summary{cursor:pointer;font-weight:600}
"""


def _e(value) -> str:
    return escape(str(value), quote=True)


def _num(value) -> str:
    if value is None:
        return "nan"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.4g}"
    return _e(value)


def _verdict(passed) -> str:
    if passed is None:
        return '<span class="other">—</span>'
    return '<span class="pass">pass</span>' if passed else '<span class="fail">FAIL</span>'


def _badge(status: str, passed) -> str:
    kind = "pass" if passed else ("fail" if status in ("failed", "error") else "other")
    return f'<span class="badge {kind}" id="run-status">{_e(status)}</span>'


def _img(image: bytes, alt: str, css_class: str = "plot", media_type: str = "image/png") -> str:
    data = base64.b64encode(image).decode("ascii")
    return (f'<figure><img class="{css_class}" alt="{_e(alt)}" '
            f'src="data:{media_type};base64,{data}"><figcaption>{_e(alt)}</figcaption></figure>')


def _table(headers: list[str], rows: list[list[str]], table_id: str = "",
           row_classes: list[str] | None = None) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = []
    for i, row in enumerate(rows):
        cls = f' class="{row_classes[i]}"' if row_classes and row_classes[i] else ""
        body.append(f"<tr{cls}>" + "".join(row) + "</tr>")
    ident = f' id="{table_id}"' if table_id else ""
    return f"<table{ident}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _td(text: str, cls: str = "") -> str:
    return f'<td class="{cls}">{text}</td>' if cls else f"<td>{text}</td>"


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width\"><title>{_e(title)}</title>"
            f"<style>{CSS}</style></head><body><main>{body}</main></body></html>\n")


# ---- a run ---------------------------------------------------------------------------------------
def _gate_rows(stages: list[dict]) -> tuple[list[list[str]], list[str]]:
    rows, classes = [], []
    for s in stages:
        for metric, d in (s.get("gate") or {}).items():
            ok = d.get("passed")
            rows.append([_td(_e(s.get("name"))), _td(_e(metric)), _td(_num(d.get("value")), "num"),
                         _td(_num(d.get("min")) if d.get("min") is not None else "", "num"),
                         _td(_num(d.get("max")) if d.get("max") is not None else "", "num"),
                         _td(str(s.get("attempts", "")), "num"), _td(_verdict(ok), "verdict")])
            classes.append("row-pass" if ok else "row-fail")
    return rows, classes


def _stage_section(s: dict, plots: list[tuple[str, bytes]]) -> str:
    label = str(s.get("name"))
    parts = [f'<section class="stage" id="stage-{_e(label)}"><h3>{_e(label)} '
             f'<span class="meta">[{_e(s.get("stage"))}]</span> {_verdict(s.get("passed"))}</h3>',
             f'<p class="meta">attempts: {_e(s.get("attempts"))} · wall time: '
             f'{_num(s.get("wall_s"))} s'
             + (" · resumed from an earlier run" if s.get("resumed") else "")
             + (f" · {_e(s['rerun_reason'])}" if s.get("rerun_reason") else "") + "</p>"]
    metrics = s.get("metrics") or {}
    gate = s.get("gate") or {}
    if metrics:
        parts.append(_table(["metric", "value", "gated"], [
            [_td(_e(k)), _td(_num(v), "num"), _td("yes" if k in gate else "")]
            for k, v in metrics.items()]))
    history = s.get("attempt_history") or []
    if len(history) > 1 or (history and not gate):
        parts.append("<h4>attempts</h4>" + _table(
            ["attempt", "passed", "wall s"] + list(gate),
            [[_td(_e(h.get("attempt"))), _td(_verdict(h.get("passed"))),
              _td(_num(h.get("wall_s")), "num")]
             + [_td(_num((h.get("gate") or {}).get(m, {}).get("value")), "num") for m in gate]
             for h in history]))
    if s.get("products"):
        parts.append("<p>products: " + ", ".join(
            f"{_e(k)} (<code>{_e(v)}</code>)" for k, v in s["products"].items()) + "</p>")
    chart = gate_chart(s)
    if chart is not None:
        parts.append(_img(chart, f"{label}: gate metrics per attempt", "plot gate-chart",
                          "image/svg+xml"))
    for name, png in plots:
        parts.append(_img(png, name))
    parts.append("</section>")
    return "".join(parts)


def _stage_plots(label: str, plots: list[tuple[str, bytes]]) -> list[tuple[str, bytes]]:
    return [(n, p) for n, p in plots if n.startswith(label + "_") or n == f"{label}.png"]


def run_page(run: RunData) -> str:
    s = run.summary
    stages = s.get("stages") or []
    title = f"devstages run {s.get('config', '')} (seed {s.get('seed', '')})"
    body = [f"<h1>{_e(title)} {_badge(str(s.get('status', 'unknown')), s.get('passed'))}</h1>",
            f'<p class="meta">folder <code>{_e(run.folder)}</code> · config file '
            f'<code>{_e(s.get("config_file", ""))}</code> · robot {_e(s.get("robot", ""))} · '
            f'wall time {_num(s.get("wall_s"))} s · logs '
            f'{_e(", ".join(s.get("logs") or []))}</p>']
    failed = s.get("failed")
    if failed:
        body.append(f'<p class="fail">stopped at stage {_e(failed.get("stage"))}: '
                    f'{_e(failed.get("reason", ""))}</p>')
    if s.get("error"):
        body.append(f'<p class="fail">error: {_e(s["error"])}</p>')
    if s.get("warnings"):
        body.append("<h2>warnings</h2><ul>" + "".join(f"<li>{_e(w)}</li>"
                                                      for w in s["warnings"]) + "</ul>")
    rows, classes = _gate_rows(stages)
    body.append("<h2>gates</h2>")
    body.append(_table(["stage", "metric", "value", "min", "max", "attempts", "verdict"], rows,
                       "gates", classes) if rows else "<p>no gate was evaluated.</p>")
    body.append("<h2>stages</h2>")
    placed: set[str] = set()
    for stage in stages:
        mine = _stage_plots(str(stage.get("name")), run.plots)
        placed |= {n for n, _ in mine}
        body.append(_stage_section(stage, mine))
    others = [(n, p) for n, p in run.plots if n not in placed]
    if others:
        body.append("<h2>other plots</h2>" + "".join(_img(p, n) for n, p in others))
    body.append("<h2>timeline</h2>")
    if run.log_problems:
        body.append("".join(f'<p class="fail">log: {_e(p)}</p>' for p in run.log_problems))
    events = run.events[:MAX_TIMELINE_ROWS]
    body.append(_table(["sim t (s)", "log", "event", "stage", "attempt", "what"], [
        [_td(f"{e['t_s']:.3f}", "num"), _td(_e(e["log"])), _td(_e(e["kind"])),
         _td(_e(e["stage"])), _td("" if e["attempt"] is None else _e(e["attempt"]), "num"),
         _td(_e(e["text"]))] for e in events], "timeline")
        + (f"<p class=\"meta\">{len(run.events) - len(events)} more events in the log "
           "(devstages replay)</p>" if len(run.events) > len(events) else ""))
    body.append("<h2>resolved config</h2><details><summary>config.yaml</summary>"
                f"<pre>{_e(run.config_text)}</pre></details>")
    versions = s.get("versions") or {}
    body.append("<h2>versions</h2>" + _table(["package", "version"], [
        [_td(_e(k)), _td(_e(v))] for k, v in versions.items()], "versions"))
    return _page(title, "".join(body))


# ---- a sweep -------------------------------------------------------------------------------------
def _point_text(point: dict) -> str:
    return ", ".join(f"{k}={json.dumps(v)}" for k, v in point.items()) or "(no grid)"


def _run_link(sweep: SweepData, run_id) -> str:
    """The run's id, linked to its own report when the run folder has one."""
    rel = f"runs/{run_id}/report.html"
    if run_id and (sweep.folder / rel).is_file():
        return f'<a href="{_e(rel)}">{_e(run_id)}</a>'
    return _e(run_id)


def sweep_page(sweep: SweepData) -> str:
    d = sweep.sweep
    title = f"devstages sweep {d.get('config', '')}"
    finished, total = d.get("runs_finished", 0), d.get("runs_total", 0)
    body = [f"<h1>{_e(title)} {_badge(str(d.get('status', '')), d.get('runs_passed') == total)}"
            "</h1>",
            f'<p class="meta">folder <code>{_e(sweep.folder)}</code> · grid '
            + _e("; ".join(f"{g['key']} = {g['values']}" for g in d.get("grid", [])) or "none")
            + f" · seeds {_e(d.get('seeds'))} · backend {_e(d.get('backend', ''))} · runs "
            f"{_e(d.get('runs_passed'))} passed of {_e(finished)} finished ({_e(total)} planned)"
            "</p>"]
    body.append("<h2>grid points</h2>")
    rows, classes = [], []
    for p in d.get("points", []):
        for st in p.get("stages", []):
            for m in st.get("metrics", []):
                bound = (st.get("gate") or {}).get(m["metric"])
                if bound is None:
                    continue
                rows.append([_td(_e(_point_text(p.get("point", {})))), _td(_e(st["name"])),
                             _td(f"{st['passed']}/{p.get('runs')}", "num"), _td(_e(m["metric"])),
                             _td(_num(m.get("median")), "num"),
                             _td(f"[{_num(m.get('q25'))}, {_num(m.get('q75'))}]", "num"),
                             _td(f"{_num(m.get('min'))} .. {_num(m.get('max'))}", "num"),
                             _td(_e(m.get("n")), "num"),
                             _td(_e(" and ".join(f"{k} {v:g}" for k, v in bound.items()
                                                 if v is not None)))])
                classes.append("row-pass" if st["passed"] == p.get("runs") else "row-fail")
    body.append(_table(["point", "stage", "passed", "metric", "median", "IQR", "range", "n",
                        "gate"], rows, "gates", classes))
    body.append("<h2>runs</h2>" + _table(
        ["run", "point", "seed", "status", "wall s", "stopped at"],
        [[_td(_run_link(sweep, r.get("run_id"))), _td(_e(_point_text(r.get("point", {})))),
          _td(_e(r.get("seed")), "num"), _td(_verdict(r.get("passed")) + " " + _e(r.get("status"))),
          _td(_num(r.get("wall_s")), "num"),
          _td(_e((r.get("failed") or {}).get("reason", "") or r.get("error") or ""))]
         for r in d.get("runs", [])], "runs"))
    if sweep.plots:
        body.append("<h2>plots</h2>" + "".join(_img(p, n) for n, p in sweep.plots))
    if sweep.table_text:
        body.append(f"<h2>table</h2><pre>{_e(sweep.table_text)}</pre>")
    return _page(title, "".join(body))
