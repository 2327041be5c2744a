"""devstages sweep on the local backend: grid x seeds, faults recorded without stopping, an
interrupted sweep resumed without redoing finished runs. Tiny configs with fake stages."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from devstages.cli import main

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent

CONFIG = """
name: tiny
seed: 0
robot: hoap2_arm
scene: {table: false, objects: []}
log: {state_hz: 0, tf_hz: 0, image_hz: 0}
stages:
  - stage: learner
    params: {rate: 0.3, noise: 0.1}
    max_attempts: 3
  - stage: consumer
    gate: {seen: {min: 0.1}}
"""


def sweep_json(out):
    return json.loads((out / "sweep.json").read_text())


def test_grid_by_seeds_on_the_local_backend(write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["sweep", str(write_config(CONFIG)), "--seeds", "2", "--grid",
                 "stages.learner.params.rate=0.1,0.3", "--workers", "2", "--out", str(out)])
    s = sweep_json(out)
    # rate 0.1 passes the learner's gate (0.5) on its 3rd attempt at best: score 0.3 + noise
    runs = {(r["point"]["stages.learner.params.rate"], r["seed"]): r for r in s["runs"]}
    assert sorted(runs) == [(0.1, 0), (0.1, 1), (0.3, 0), (0.3, 1)]
    assert all(r["status"] == "passed" for (rate, _), r in runs.items() if rate == 0.3)
    assert code == (0 if all(r["passed"] for r in s["runs"]) else 1)
    for r in s["runs"]:
        folder = out / "runs" / r["run_id"]
        assert (folder / "run.mcap").is_file() and (folder / "summary.json").is_file()
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["seed"] == r["seed"]
        assert summary["stages"][0]["config"]["params"]["rate"] == \
            r["point"]["stages.learner.params.rate"]
        assert r["stages"][0]["metrics"] == summary["stages"][0]["metrics"]
        assert r["wall_s"] > 0 and r["exit_code"] in (0, 1)
    # the same seed, another grid value: the same random draws, a higher score
    assert runs[(0.3, 0)]["stages"][0]["attempts"] <= runs[(0.1, 0)]["stages"][0]["attempts"]
    assert runs[(0.3, 0)]["seed"] == 0 and runs[(0.3, 0)]["stages"][0]["metrics"]["score"] != \
        runs[(0.3, 1)]["stages"][0]["metrics"]["score"]
    with open(out / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and {"stages.learner.params.rate", "seed", "status", "passed",
                               "exit_code", "wall_s", "learner.score", "learner.attempts",
                               "consumer.seen"} <= set(rows[0])
    by_point = {p["point"]["stages.learner.params.rate"]: p for p in s["points"]}
    learner = by_point[0.3]["stages"][0]
    assert learner["pass_rate"] == 1.0 and learner["reached"] == 2
    score = next(m for m in learner["metrics"] if m["metric"] == "score")
    scores = sorted(runs[(0.3, k)]["stages"][0]["metrics"]["score"] for k in (0, 1))
    assert score["median"] == pytest.approx(sum(scores) / 2) and score["min"] == scores[0]
    assert (out / "plots" / "learner.score.png").is_file()
    assert (out / "plots" / "consumer.seen.png").is_file()
    text = capsys.readouterr()
    assert "stages.learner.params.rate=0.3: 2 run(s)" in text.out
    assert "done 4/4, running 0" in text.err
    # the same command again runs nothing; one more seed runs only the new ones
    assert main(["sweep", str(write_config(CONFIG)), "--seeds", "2", "--grid",
                 "stages.learner.params.rate=0.1,0.3", "--out", str(out)]) == code
    assert "all 4 run(s) finished earlier" in capsys.readouterr().err
    before = {r["run_id"]: r["wall_s"] for r in s["runs"]}
    main(["sweep", str(write_config(CONFIG)), "--seeds", "3", "--grid",
          "stages.learner.params.rate=0.1,0.3", "--out", str(out)])
    assert "4 finished earlier, 2 to run" in capsys.readouterr().err
    again = sweep_json(out)
    assert len(again["runs"]) == 6
    assert {r["run_id"]: r["wall_s"] for r in again["runs"] if r["run_id"] in before} == before


def test_crashed_and_killed_runs_are_recorded_and_the_sweep_goes_on(write_config,
                                                                    fake_registry, tmp_path,
                                                                    capsys):
    out = tmp_path / "sweep"
    path = write_config(CONFIG + "  - stage: exiter\n")
    args = ["sweep", str(path), "--grid", "stages.exiter.params.mode=none,raise,kill_self",
            "--workers", "2", "--out", str(out)]
    assert main(args) == 1
    s = sweep_json(out)
    status = {r["point"]["stages.exiter.params.mode"]: r["status"] for r in s["runs"]}
    assert status == {"none": "passed", "raise": "crashed", "kill_self": "killed"}
    assert s["status"] == "done" and s["runs_passed"] == 1
    crashed = next(r for r in s["runs"] if r["status"] == "crashed")
    assert crashed["exit_code"] == 3
    assert "the run crashed (RuntimeError: exiter crashed on purpose)" in crashed["error"]
    killed = next(r for r in s["runs"] if r["status"] == "killed")
    assert killed["error"] == "killed by SIGKILL" and killed["exit_code"] == -9
    # the stages before the fault passed and are in the record
    assert [st["passed"] for st in crashed["stages"]] == [True, True, False]
    log = (out / "runs" / crashed["run_id"] / "output.log").read_text()
    assert "Traceback" in log  # the crash's traceback is kept beside its run
    point = next(p for p in s["points"] if p["point"] == {"stages.exiter.params.mode": "raise"})
    assert point["status"] == {"crashed": 1}
    assert [st["pass_rate"] for st in point["stages"]] == [1.0, 1.0, 0.0]
    err = capsys.readouterr().err
    assert "crashed: devstages: the run crashed (RuntimeError" in err
    # a killed run is unfinished: the same command runs it again (and only it); a crash is
    # kept unless asked for
    main(args)
    assert "2 finished earlier, 1 to run" in capsys.readouterr().err
    main(args + ["--rerun-crashed"])
    assert "1 finished earlier, 2 to run" in capsys.readouterr().err


SLOW = """
name: slow
robot: hoap2_arm
scene: {table: false, objects: []}
log: {state_hz: 0, tf_hz: 0, image_hz: 0, flush_s: 0.2}
stages:
  - stage: sleeper
    params: {messages: 1, pause_s: 0.01}
"""

DRIVER = """
import sys
sys.path.insert(0, {tests!r})
import fake_stages
from devstages.stages import registry
registry.STAGES.update(fake_stages.TABLE)
from devstages.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_interrupted_sweep_resumes_without_redoing_finished_runs(write_config, fake_registry,
                                                                 tmp_path, capsys):
    out = tmp_path / "sweep"
    path = write_config(SLOW)
    args = ["sweep", str(path), "--seeds", "2", "--grid",
            "stages.sleeper.params.messages=1,400", "--workers", "2", "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    driver = subprocess.Popen([sys.executable, "-c", DRIVER.format(tests=str(TESTS)), *args],
                              cwd=tmp_path, env=env, stderr=subprocess.PIPE, text=True)
    # Ctrl-C once the two short runs are done and the two long ones (4 s each) have started
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done = list((out / "runs").glob("*/result.json")) if (out / "runs").is_dir() else []
        started = list((out / "runs").glob("*.partial/run/summary.json")) \
            if (out / "runs").is_dir() else []
        if len(done) >= 2 and len(started) == 2:
            break
        time.sleep(0.05)
    driver.send_signal(signal.SIGINT)
    err = driver.communicate(timeout=60)[1]
    assert driver.returncode == 130, err
    assert "sweep interrupted" in err and "Traceback" not in err
    s = sweep_json(out)
    assert s["status"] == "interrupted"
    assert sorted(r["point"]["stages.sleeper.params.messages"] for r in s["runs"]) == [1, 1]
    finished = {r["run_id"]: (out / "runs" / r["run_id"] / "result.json").read_text()
                for r in s["runs"]}
    # the interrupted runs closed their logs (the scheduler saw the interrupt)
    partial = sorted((out / "runs").glob("*.partial"))
    assert len(partial) == 2
    for folder in partial:
        summary = json.loads((folder / "run" / "summary.json").read_text())
        assert summary["status"] == "interrupted"
    # the same command finishes only the two unfinished runs
    code = main(args)
    assert code == 0
    assert "2 finished earlier, 2 to run" in capsys.readouterr().err
    s = sweep_json(out)
    assert s["status"] == "done" and s["runs_passed"] == 4
    assert not list((out / "runs").glob("*.partial"))
    for run_id, text in finished.items():
        assert (out / "runs" / run_id / "result.json").read_text() == text


def test_grid_keys_are_checked_before_anything_runs(write_config, fake_registry, tmp_path,
                                                    capsys):
    path = write_config(CONFIG)
    out = tmp_path / "sweep"
    cases = [
        (["--grid", "stages.lerner.params.rate=0.1"],
         "--grid: stages.lerner: no such stage (by label or index); did you mean 'learner'? "
         "(at stages.lerner.params.rate=0.1)"),
        (["--grid", "stages.learner.params.rate=0.1,fast"],
         "--grid: stages[0].params.rate: expected number, got string 'fast' (at "
         "stages.learner.params.rate=\"fast\")"),
        (["--grid", "stages.learner.params.rate"], "--grid: stages.learner.params.rate: "
         "expected KEY.PATH=v1,v2,..."),
        (["--grid", "seed=1,1"], "a value is listed twice"),
        (["--seeds", "0"], "--seeds: expected at least 1"),
        (["--address", "ray://x:10001"], "--address: only with --backend ray"),
    ]
    for extra, expected in cases:
        assert main(["sweep", str(path), "--out", str(out), *extra]) == 2, extra
        err = capsys.readouterr().err
        assert expected in err and err.count("\n") == 1, err
    assert not out.exists()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x.txt").write_text("keep")
    assert main(["sweep", str(path), "--out", str(tmp_path / "other")]) == 2
    assert "holds no sweep.json" in capsys.readouterr().err


def test_ray_backend_without_ray_is_one_line(write_config, fake_registry, tmp_path, capsys,
                                             monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    out = tmp_path / "sweep"
    assert main(["sweep", str(write_config(CONFIG)), "--backend", "ray", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert err == "devstages: --backend: ray: Ray is not installed; install the extra: " \
                  "pip install 'devstages[ray]'\n"
    assert not out.exists()
