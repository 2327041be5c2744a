"""NaN, +inf and -inf metrics: a gated one fails its gate saying so, whatever its bound; ungated
ones are kept as they are in summary.json and the log, and every reader reads them back (replay,
report, resume, sweep)."""

import json
import math

import pytest

from devstages.cli import main
from devstages.record.reader import read_log

RUN = """
name: nonfinite
robot: hoap2_arm
scene: {{table: false, objects: []}}
stages:
  - stage: learner
    params: {{rate: 0.6}}
  - stage: nonfinite
{gate}"""
STORED = {"nan_metric": "nan", "pos_inf": "inf", "neg_inf": "-inf", "fine": 1.0}


def run(write_config, tmp_path, gate: str = "", name: str = "run") -> tuple[int, dict]:
    out = tmp_path / name
    config = write_config(RUN.format(gate=gate), f"{name}.yaml")
    code = main(["run", str(config), "--out", str(out), "--quiet"])
    return code, json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize("gate, metric, shown", [
    ("{neg_inf: {max: 0.0}}", "neg_inf", "-inf"),  # -inf < 0: would pass a max gate
    ("{pos_inf: {min: 0.0}}", "pos_inf", "inf"),  # +inf > 0: would pass a min gate
    ("{nan_metric: {min: 0.0, max: 1.0}}", "nan_metric", "nan"),
])
def test_a_non_finite_gated_metric_fails_its_gate_saying_so(write_config, fake_registry,
                                                            tmp_path, capsys, gate, metric,
                                                            shown):
    code, summary = run(write_config, tmp_path, f"    gate: {gate}\n")
    assert code == 1 and summary["status"] == "failed" and not summary["passed"]
    failed = summary["failed"]
    assert failed["stage"] == "nonfinite" and failed["metric"] == metric
    assert failed["value"] == shown
    assert f"{metric} = {shown}, not a finite number" in failed["reason"]
    assert f"{metric} = {shown}, not a finite number" in capsys.readouterr().err
    assert summary["stages"][1]["gate"][metric] == {
        **summary["stages"][1]["gate"][metric], "value": shown, "passed": False}


def test_ungated_non_finite_metrics_are_kept_in_summary_and_log(write_config, fake_registry,
                                                                tmp_path, capsys):
    code, summary = run(write_config, tmp_path)
    assert code == 0 and summary["passed"]
    assert summary["stages"][1]["metrics"] == STORED
    out = tmp_path / "run"
    log = read_log(out / "run.mcap")
    assert log.complete
    [metrics] = [m.data for m in log.on("/nonfinite/metrics")]
    assert metrics == {"attempt": 1, "fine": 1.0,
                       "nonfinite": "nan_metric=nan, pos_inf=inf, neg_inf=-inf"}
    # replay: the timeline's metrics are the summary's, and --json is valid JSON
    capsys.readouterr()
    assert main(["replay", str(out), "--json"]) == 0
    timeline = json.loads(capsys.readouterr().out)
    assert timeline["stages"][1]["metrics"] == STORED and timeline["passed"]
    assert main(["replay", str(out)]) == 0
    text = capsys.readouterr().out
    assert "nan_metric=nan, pos_inf=inf, neg_inf=-inf, fine=1" in text
    assert "run: PASSED" in text
    # report: written with the run, and again by the command, with the values shown
    assert main(["report", str(out)]) == 0
    assert capsys.readouterr().err == ""
    html = (out / "report.html").read_text()
    assert all(f">{v}<" in html for v in ("nan", "inf", "-inf"))


def test_resume_judges_a_stored_non_finite_metric_as_the_gate_did(write_config, fake_registry,
                                                                  tmp_path, capsys):
    code, _ = run(write_config, tmp_path)
    assert code == 0
    out = tmp_path / "run"
    config = write_config(RUN.format(gate=""), "run.yaml")
    # the same gate: both stages are kept, nothing runs again
    assert main(["run", str(config), "--resume", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [s.get("resumed") for s in summary["stages"]] == [True, True]
    assert summary["stages"][1]["metrics"] == STORED
    # a gate on the stored -inf now: failing it, as a fresh run's gate would, reruns the stage
    assert main(["run", str(config), "--resume", str(out), "--quiet",
                 "--set", "stages.nonfinite.gate.neg_inf.max=0"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert "neg_inf = -inf, not a finite number" in summary["stages"][1]["rerun_reason"]
    assert summary["failed"]["metric"] == "neg_inf"


def test_a_sweep_records_non_finite_metrics_and_counts_a_failed_gate(write_config,
                                                                     fake_registry, tmp_path,
                                                                     capsys):
    config = write_config(RUN.format(gate="    gate: {pos_inf: {min: 0.0}}\n"), "sw.yaml")
    out = tmp_path / "sweep"
    code = main(["sweep", str(config), "--seeds", "1", "--workers", "1", "--out", str(out),
                 "--quiet"])
    assert code == 1
    sweep = json.loads((out / "sweep.json").read_text())
    [result] = sweep["runs"]
    assert result["status"] == "failed" and not result["passed"]
    stage = result["stages"][1]
    assert stage["metrics"] == STORED and not stage["passed"]
    assert sweep["runs_passed"] == 0
    assert "nonfinite.pos_inf" in (out / "sweep.csv").read_text()


AHM = """
name: ahm
robot: baltazar
scene:
  image: {width_px: 64, height_px: 48}
  objects:
    - {name: target, shape: sphere, colour: orange, size_m: 0.03, kinematic: true,
       on_table: false, position_m: [0.4, 0.0, 0.8]}
stages:
  - stage: arm_head_map
    params: {samples: 12, test_targets: 4, test_postures: 4, compare_babbling: false,
             curve_samples: [12]}
    gate: {samples: {min: 1}}
"""


def test_arm_head_map_of_few_samples_leaves_a_nan_that_every_reader_reads(write_config,
                                                                          tmp_path, capsys):
    """A built-in stage at a small size: arm_head_map of 12 samples leaves a metric NaN."""
    out = tmp_path / "ahm"
    config = write_config(AHM, "ahm.yaml")
    code = main(["run", str(config), "--out", str(out), "--quiet"])
    assert code == 0
    metrics = json.loads((out / "summary.json").read_text())["stages"][0]["metrics"]
    nonfinite = {k: v for k, v in metrics.items() if isinstance(v, str)}
    assert nonfinite and set(nonfinite.values()) <= {"nan", "inf", "-inf"}
    assert all(math.isfinite(v) for v in metrics.values() if not isinstance(v, str))
    capsys.readouterr()
    assert main(["replay", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stages"][0]["metrics"] == metrics
    assert main(["report", str(out)]) == 0 and (out / "report.html").is_file()
