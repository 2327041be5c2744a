"""report.html: written at the end of every run and by `devstages report`, self-contained, and
rendered by a real headless Chromium: the page's own DOM after rendering is read back (gate
table rows, plots decoded with a width) and a screenshot is not blank."""

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from devstages.cli import main
from fake_stages import TABLE, LearnerStage, registered_stages

CONFIG = """
name: tiny
seed: 2
robot: baltazar
stages:
  - stage: plotter
    max_attempts: 3
  - stage: consumer
    gate: {seen: {min: 100.0}}
"""
CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome",
                                            "google-chrome-stable") if shutil.which(n)), None)
DOM_CHECK = """<script>
window.addEventListener("load", () => {
  const imgs = [...document.querySelectorAll("img.plot")];
  const out = {
    gate_rows: document.querySelectorAll("#gates tbody tr").length,
    failed_rows: document.querySelectorAll("#gates tbody tr.row-fail").length,
    plots: imgs.length,
    plots_decoded: imgs.filter(i => i.complete && i.naturalWidth > 0).length,
    plot_width_px: imgs.length ? imgs[0].getBoundingClientRect().width : 0,
    timeline_rows: document.querySelectorAll("#timeline tbody tr").length,
    status: (document.getElementById("run-status") || {}).textContent,
    outside_requests: performance.getEntriesByType("resource").length};
  const pre = document.createElement("pre");
  pre.id = "dom-check";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


class PlotterStage(LearnerStage):
    """The learner, drawing a plot of its own as stages do (plots/<label>_*.png)."""

    name = "plotter"

    def run(self, ctx, attempt):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        metrics = super().run(ctx, attempt)
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot([0, 1, 2], [0, metrics["score"], 1])
        fig.savefig(ctx.plots_dir / f"{ctx.label}_score.png")
        plt.close(fig)
        return metrics


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    (tmp / "c.yaml").write_text(CONFIG)
    with registered_stages({**TABLE, "plotter": PlotterStage}):
        assert main(["run", str(tmp / "c.yaml"), "--out", str(tmp / "run"), "--quiet"]) == 1
    return tmp / "run"


def test_every_run_writes_a_self_contained_report(tiny_run):
    page = (tiny_run / "report.html").read_text()
    assert "<script" not in page and "http://" not in page and "https://" not in page
    assert page.count("data:image/svg+xml;base64,") == 2  # the gate chart of each stage
    assert page.count("data:image/png;base64,") == 1  # the plotter stage's own plot
    summary = json.loads((tiny_run / "summary.json").read_text())
    assert summary["status"] == "failed"


def test_report_command_rewrites_it_and_bad_input_is_one_line(tiny_run, tmp_path, capsys):
    target = tmp_path / "r.html"
    assert main(["report", str(tiny_run), "--out", str(target)]) == 0
    assert target.read_text() == (tiny_run / "report.html").read_text()
    capsys.readouterr()
    cut = tmp_path / "cut"
    cut.mkdir()
    text = (tiny_run / "summary.json").read_text()
    (cut / "summary.json").write_text(text[: len(text) // 2])
    for bad in (cut, tmp_path / "nothing", tmp_path):
        assert main(["report", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(bad) in err[0], err


def test_sweep_folder_report(tiny_run, tmp_path):
    sweep = {"config": "tiny", "grid": [{"key": "seed", "values": [1, 2]}], "seeds": [1],
             "status": "finished", "runs_total": 2, "runs_finished": 2, "runs_passed": 1,
             "points": [{"point": {"seed": 1}, "runs": 1, "stages": [{
                 "name": "plotter", "passed": 1, "gate": {"score": {"min": 0.5, "max": None}},
                 "metrics": [{"metric": "score", "median": 0.6, "q25": 0.6, "q75": 0.6,
                              "min": 0.6, "max": 0.6, "n": 1}]}]}],
             "runs": [{"run_id": "p0-s1", "point": {"seed": 1}, "seed": 1, "status": "passed",
                       "passed": True, "wall_s": 1.0}]}
    (tmp_path / "sweep.json").write_text(json.dumps(sweep))
    (tmp_path / "plots").mkdir()
    shutil.copy(next((tiny_run / "plots").glob("*.png")), tmp_path / "plots" / "score.png")
    (tmp_path / "runs" / "p0-s1").mkdir(parents=True)
    shutil.copy(tiny_run / "report.html", tmp_path / "runs" / "p0-s1" / "report.html")
    assert main(["report", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text()
    assert '<a href="runs/p0-s1/report.html">p0-s1</a>' in page
    assert page.count("data:image/png;base64,") == 1


def _chromium(*args, timeout=90):
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                           "--no-first-run", "--disable-extensions", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium on this machine (.ci/run installs it)")
def test_chromium_renders_gate_table_and_plots(tiny_run, tmp_path):
    page = (tiny_run / "report.html").read_text()
    checked = tmp_path / "checked.html"
    checked.write_text(page.replace("</body>", DOM_CHECK + "</body>"))
    profile = tmp_path / "profile"
    done = _chromium(f"--user-data-dir={profile}", "--virtual-time-budget=10000",
                     "--dump-dom", checked.as_uri())
    found = re.search(r'<pre id="dom-check">(.*?)</pre>', done.stdout, re.S)
    assert found, done.stdout[-2000:] + done.stderr[-2000:]
    dom = json.loads(html.unescape(found.group(1)))
    summary = json.loads((tiny_run / "summary.json").read_text())
    gated = sum(len(s["gate"]) for s in summary["stages"])
    assert dom["gate_rows"] == gated == 2 and dom["failed_rows"] == 1
    assert dom["plots"] >= 3 and dom["plots_decoded"] == dom["plots"]
    assert dom["plot_width_px"] > 100 and dom["timeline_rows"] >= 8
    assert dom["status"] == "failed" and dom["outside_requests"] == 0

    shot = tmp_path / "shot.png"
    _chromium(f"--user-data-dir={profile}", "--hide-scrollbars", "--window-size=1200,1400",
              f"--screenshot={shot}", (tiny_run / "report.html").as_uri())
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3)
    assert len(np.unique(pixels, axis=0)) > 100  # text, tables and plots, not a blank page
    fail_red = np.all(np.abs(pixels.astype(int) - (197, 34, 31)) < 12, axis=1).sum()
    assert fail_red > 200  # the run's "failed" badge is drawn
