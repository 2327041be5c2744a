"""A stage that ends the process itself (sys.exit with any code, KeyboardInterrupt raised inside
it) is a crash (exit 3) or an interruption (130), never a pass (0) or a failed gate (1); the
summary and a sweep say what the run really was."""

import json

import pytest

from devstages.cli import main

CONFIG = """
name: exits
robot: hoap2_arm
scene: {table: false, objects: []}
log: {state_hz: 0, tf_hz: 0, image_hz: 0}
stages:
  - stage: learner
    params: {rate: 0.6}
  - stage: exiter
"""


@pytest.mark.parametrize("mode, code_asked", [
    ("exit_0", "0"), ("exit_1", "1"), ("exit_message", "'exiter leaves on purpose'")])
def test_sys_exit_in_a_stage_is_a_crash(write_config, fake_registry, tmp_path, capsys, mode,
                                        code_asked):
    out = tmp_path / "run"
    code = main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet",
                 "--set", f"stages.exiter.params.mode={mode}"])
    assert code == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "error" and not summary["passed"]
    assert summary["error"] == (f"StageExited: a stage ended the process "
                                f"(SystemExit({code_asked})) in stage 'exiter'")
    assert [s["passed"] for s in summary["stages"]] == [True, False]
    assert "devstages: the run crashed (StageExited" in capsys.readouterr().err
    assert (out / "report.html").is_file()


def test_keyboard_interrupt_in_a_stage_is_an_interruption(write_config, fake_registry,
                                                          tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet",
                 "--set", "stages.exiter.params.mode=keyboard_interrupt"])
    assert code == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and not summary["passed"]
    assert main(["replay", str(out)]) == 0
    assert "run: INTERRUPTED" in capsys.readouterr().out


def test_a_sweep_records_what_such_runs_were(write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["sweep", str(write_config(CONFIG)), "--seeds", "1", "--grid",
                 "stages.exiter.params.mode=exit_0,exit_message,keyboard_interrupt",
                 "--workers", "2", "--out", str(out), "--quiet"])
    assert code == 1
    sweep = json.loads((out / "sweep.json").read_text())
    status = {r["point"]["stages.exiter.params.mode"]: (r["status"], r["exit_code"])
              for r in sweep["runs"]}
    assert status == {"exit_0": ("crashed", 3), "exit_message": ("crashed", 3),
                      "keyboard_interrupt": ("interrupted", 130)}
    assert sweep["runs_passed"] == 0
    crashed = next(r for r in sweep["runs"] if r["status"] == "crashed")
    assert "the run crashed (StageExited: a stage ended the process" in crashed["error"]
