"""A sweep's report: sweep.csv (one row per run), the table per grid point (pass rate per stage,
median and spread of each metric) and plots of each gate metric against the grid values and
across seeds."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np


def _number(value) -> float:
    """A stored metric (a number, or "nan", "inf", "-inf") as a float."""
    if value in ("nan", "inf", "-inf"):
        return float(value)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else float("nan")


def stage_labels(results: list[dict]) -> list[str]:
    labels: list[str] = []
    for r in results:
        for s in r["stages"]:
            if s["name"] not in labels:
                labels.append(s["name"])
    return labels


def gate_metrics(results: list[dict]) -> list[tuple[str, str, dict]]:
    """(stage label, metric, bound) of every gated metric seen, in curriculum order."""
    seen: dict[tuple[str, str], dict] = {}
    for r in results:
        for s in r["stages"]:
            for metric, bound in s.get("gate", {}).items():
                seen.setdefault((s["name"], metric), bound)
    return [(stage, metric, bound) for (stage, metric), bound in seen.items()]


def csv_rows(results: list[dict], grid_keys: list[str]) -> tuple[list[str], list[list]]:
    labels = stage_labels(results)
    metric_cols: dict[str, list[str]] = {label: [] for label in labels}
    for r in results:
        for s in r["stages"]:
            for m in s["metrics"]:
                if m not in metric_cols[s["name"]]:
                    metric_cols[s["name"]].append(m)
    header = ["run_id", *grid_keys, "seed", "status", "passed", "exit_code", "wall_s",
              "run_wall_s", "host", "task_attempts"]
    for label in labels:
        header += [f"{label}.passed", f"{label}.attempts"]
        header += [f"{label}.{m}" for m in metric_cols[label]]
    rows = []
    for r in results:
        row = [r["run_id"], *[json.dumps(r["point"].get(k)) if isinstance(
            r["point"].get(k), (list, dict)) else r["point"].get(k) for k in grid_keys],
            r["seed"], r["status"], r["passed"], r["exit_code"], r["wall_s"],
            r.get("run_wall_s"), r.get("host"), r.get("task_attempts", 1)]
        stages = {s["name"]: s for s in r["stages"]}
        for label in labels:
            s = stages.get(label)
            row += [s["passed"] if s else "", s["attempts"] if s else ""]
            row += [("" if s is None or s["metrics"].get(m) is None else s["metrics"][m])
                    for m in metric_cols[label]]
        rows.append(row)
    return header, rows


def write_csv(path: Path, results: list[dict], grid_keys: list[str]) -> None:
    header, rows = csv_rows(results, grid_keys)
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
    tmp.replace(path)


def spread(values: list[float]) -> dict:
    v = np.array([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "median": None, "q25": None, "q75": None, "min": None, "max": None,
                "mean": None, "std": None}
    return {"n": int(v.size), "median": float(np.median(v)),
            "q25": float(np.percentile(v, 25)), "q75": float(np.percentile(v, 75)),
            "min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
            "std": float(v.std(ddof=1)) if v.size > 1 else 0.0}


def point_table(results: list[dict], points: list[dict]) -> list[dict]:
    """Per grid point: runs, outcomes, and per stage its pass rate (over every finished run of
    the point: a stage a run never reached did not pass) and each metric's spread."""
    out = []
    for index, point in enumerate(points):
        runs = [r for r in results if r["point_index"] == index]
        entry = {"point": point, "runs": len(runs),
                 "status": {k: sum(r["status"] == k for r in runs)
                            for k in sorted({r["status"] for r in runs})},
                 "passed_rate": (sum(r["passed"] for r in runs) / len(runs)) if runs else None,
                 "stages": []}
        for label in stage_labels(runs):
            records = [s for r in runs for s in r["stages"] if s["name"] == label]
            metrics = []
            for m in dict.fromkeys(k for s in records for k in s["metrics"]):
                metrics.append({"metric": m, **spread([_number(s["metrics"].get(m))
                                                      for s in records])})
            entry["stages"].append({
                "name": label, "reached": len(records),
                "passed": sum(s["passed"] for s in records),
                "pass_rate": sum(s["passed"] for s in records) / len(runs),
                "attempts": spread([_number(s["attempts"]) for s in records]),
                "gate": next((s["gate"] for s in records if s.get("gate")), {}),
                "metrics": metrics})
        out.append(entry)
    return out


def _fmt(v) -> str:
    if v is None:
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def format_table(points: list[dict], gated_only: bool = False) -> str:
    """The table per grid point: per stage the pass rate and each metric's median [q25, q75]
    (min..max), the gate beside a gated one; gated_only (the terminal) drops the others."""
    lines = []
    for p in points:
        where = ", ".join(f"{k}={json.dumps(v)}" for k, v in p["point"].items()) or "(no grid)"
        passed = p["status"].get("passed", 0)
        lines.append(f"{where}: {p['runs']} run(s), {passed}/{p['runs']} passed"
                     + "".join(f", {n} {k}" for k, n in p["status"].items() if k != "passed"))
        for s in p["stages"]:
            lines.append(f"  {s['name']}: pass rate {s['passed']}/{p['runs']}, "
                         f"attempts median {_fmt(s['attempts']['median'])}")
            for m in s["metrics"]:
                gated = m["metric"] in s["gate"]
                if gated_only and not gated:
                    continue
                bound = "  gate " + " ".join(f"{k} {v:g}" for k, v in
                                             s["gate"][m["metric"]].items()
                                             if v is not None) if gated else ""
                lines.append(f"    {m['metric']}: median {_fmt(m['median'])} "
                             f"[{_fmt(m['q25'])}, {_fmt(m['q75'])}] "
                             f"({_fmt(m['min'])}..{_fmt(m['max'])}, n={m['n']}){bound}")
    return "\n".join(lines)


def plot_gate_metrics(results: list[dict], grid_keys: list[str], plots_dir: Path) -> list[Path]:
    """One figure per gate metric: against each grid key's values (every run, median line),
    and against the seed (one line per grid point), with the gate's bound."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plots_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for stage, metric, bound in gate_metrics(results):
        values = []
        for r in results:
            s = next((s for s in r["stages"] if s["name"] == stage), None)
            values.append(_number(s["metrics"].get(metric)) if s else float("nan"))
        panels = len(grid_keys) + 1
        fig, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 3.4), squeeze=False)
        for ax, key in zip(axes[0], grid_keys):
            levels = list(dict.fromkeys(json.dumps(r["point"][key]) for r in results))
            numeric = all(isinstance(json.loads(lv), (int, float)) for lv in levels)
            xs = [json.loads(lv) if numeric else levels.index(lv) for lv in levels]
            run_x = [json.loads(json.dumps(r["point"][key])) if numeric
                     else levels.index(json.dumps(r["point"][key])) for r in results]
            ax.scatter(run_x, values, s=14, alpha=0.6, label="runs")
            medians = []
            for lv, x in zip(levels, xs):
                v = [val for r, val in zip(results, values)
                     if json.dumps(r["point"][key]) == lv and math.isfinite(val)]
                medians.append(float(np.median(v)) if v else float("nan"))
            order = np.argsort(xs)
            ax.plot(np.array(xs)[order], np.array(medians)[order], "k-", lw=1.2, label="median")
            if not numeric:
                ax.set_xticks(range(len(levels)), levels, rotation=20, fontsize=7)
            ax.set_xlabel(key, fontsize=8)
            ax.set_ylabel(metric, fontsize=8)
        ax = axes[0][-1]
        for index in sorted({r["point_index"] for r in results}):
            pts = sorted((r["seed"], val) for r, val in zip(results, values)
                         if r["point_index"] == index)
            label = ", ".join(f"{k.rsplit('.', 1)[-1]}={json.dumps(v)}" for k, v in
                              next(r["point"] for r in results
                                   if r["point_index"] == index).items()) or "runs"
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=0.8, label=label)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.set_xlabel("seed", fontsize=8)
        ax.set_ylabel(metric, fontsize=8)
        ax.legend(fontsize=6)
        for ax in axes[0]:
            for key in ("min", "max"):
                if bound.get(key) is not None:
                    ax.axhline(bound[key], color="r", ls="--", lw=0.8)
            ax.tick_params(labelsize=7)
        limits = " ".join(f"{k} {v:g}" for k, v in bound.items() if v is not None)
        fig.suptitle(f"{stage}: {metric} (gate {limits}, red)", fontsize=9)
        fig.tight_layout()
        path = plots_dir / f"{stage}.{metric}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written
