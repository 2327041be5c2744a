"""`devstages report`: one self-contained report.html for a run folder or a sweep folder.

Everything is inside the file (CSS inline, plots as base64 PNG, no script, no fonts or assets
from the network), so it opens from disk, in a mail attachment or on an offline laptop.
- load.py    reads a run folder (summary.json, config.yaml, plots/, the log's events) or a sweep
             folder (sweep.json, plots/), checking it is one: bad input is an InputError
- charts.py  the report's own charts (each gated metric per attempt against its bound)
- page.py    the HTML
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

REPORT_NAME = "report.html"


def write_report(folder: Path, out: Path | None = None,
                 warn: Callable[[str], None] | None = None) -> Path:
    """Write the report of a run folder (or a sweep folder) and return its path; `warn` hears
    each problem of the run's logs (what was skipped or cut short), one line each."""
    from devstages.html_report import load, page

    folder = Path(folder)
    if load.is_sweep_folder(folder):
        html = page.sweep_page(load.load_sweep(folder))
    else:
        run = load.load_run(folder)
        for line in run.log_problems if warn is not None else ():
            warn(line)
        html = page.run_page(run)
    target = Path(out) if out is not None else folder / REPORT_NAME
    tmp = target.with_suffix(target.suffix + ".tmp")
    tmp.write_text(html, encoding="utf-8")
    tmp.replace(target)
    return target


def write_report_after(folder: Path, say) -> None:
    """write_report at the end of a run or a sweep, whose results are already on disk: a report
    that cannot be drawn is one line through `say`, never a failed run."""
    try:
        write_report(folder)
    except Exception as exc:  # noqa: BLE001
        say(f"report.html not written: {type(exc).__name__}: {exc}")
