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
        assert (folder / "report.html").is_file()
    # the sweep's own page, linking every run's report
    page = (out / "report.html").read_text()
    assert all(f"runs/{r['run_id']}/report.html" in page for r in s["runs"])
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
    # the speed-up: the sweep's wall time against the sum of its runs' times
    run_sum = sum(r["wall_s"] for r in s["runs"])
    assert s["sum_run_wall_s"] == pytest.approx(run_sum, abs=1e-2)
    assert [i["runs"] for i in s["invocations"]] == [4]
    assert 0 < s["wall_s"] < run_sum + 5 and s["speedup"] == pytest.approx(
        run_sum / s["wall_s"], rel=1e-2)
    assert f"for 4 run(s) whose times sum to {run_sum:.1f} s, speed-up " \
        f"{s['speedup']:.2f}x" in text.out
    # the table: every metric in table.txt (the terminal shows the gated ones)
    table = (out / "table.txt").read_text()
    assert "    samples: median" in table and "samples: median" not in text.out
    assert "    score: median" in table and "gate min 0.5" in table
    # two workers: the first two runs went at once
    spans = sorted((r["started_unix_s"], r["started_unix_s"] + r["wall_s"]) for r in s["runs"])
    assert spans[1][0] < spans[0][1]
    # each run was written where its task ran (here, the sweep folder) and moved in place
    assert all(r["task_dir"].endswith(f"{r['run_id']}.partial") and r["task_attempts"] == 1
               for r in s["runs"])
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
    # the invocations that ran runs add up to the sweep's time (the one that ran none does not)
    assert [i["runs"] for i in again["invocations"]] == [4, 2]
    assert again["wall_s"] == pytest.approx(sum(i["wall_s"] for i in again["invocations"]),
                                            abs=1e-2)


def test_crashed_and_killed_runs_are_recorded_and_the_sweep_goes_on(write_config,
                                                                    fake_registry, tmp_path,
                                                                    capsys):
    out = tmp_path / "sweep"
    path = write_config(CONFIG + "  - stage: exiter\n")
    args = ["sweep", str(path), "--seeds", "1", "--grid",
            "stages.exiter.params.mode=none,raise,kill_self,fail", "--workers", "2",
            "--out", str(out)]
    assert main(args) == 1
    s = sweep_json(out)
    status = {r["point"]["stages.exiter.params.mode"]: r["status"] for r in s["runs"]}
    assert status == {"none": "passed", "raise": "crashed", "kill_self": "killed",
                      "fail": "failed"}
    assert s["status"] == "done" and s["runs_passed"] == 1
    failed = next(r for r in s["runs"] if r["status"] == "failed")
    assert failed["exit_code"] == 1 and failed["failed"]["stage"] == "exiter"
    assert failed["stages"][-1]["metrics"] == {"alive": 0.0}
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
    assert "3 finished earlier, 1 to run" in capsys.readouterr().err
    main(args + ["--rerun-crashed"])
    assert "2 finished earlier, 2 to run" in capsys.readouterr().err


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
import signal
import sys
# a shell's background job (CI run with '&') inherits SIGINT ignored: this test stands for a
# terminal's Ctrl-C, so it gets the default handler back
signal.signal(signal.SIGINT, signal.default_int_handler)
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
    # the same command in another terminal meanwhile is refused (it would clear these runs)
    assert main(args) == 2
    assert "another devstages sweep is running in this folder" in capsys.readouterr().err
    assert len(list((out / "runs").glob("*.partial/run/summary.json"))) == 2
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
        (["--grid", "stages.learner.params.rate=1,1"], "a value is listed twice"),
        (["--grid", "seed=1,2"], "--grid: seed: seeds are swept by --seeds N"),
        (["--seeds", "0"], "--seeds: expected 1 to 1000, got 0"),
        (["--address", "ray://x:10001"], "--address: only with --backend ray"),
        (["--set", "stages.learner.params.rate=0.2", "--grid", "stages.learner.params.rate=1,2"],
         "--grid: stages.learner.params.rate: is also given by --set"),
    ]
    # --seeds N is not optional (as the issue writes it): how many seeds is the sweep's point
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: devstages sweep ")
    assert err.endswith("\ndevstages: the following arguments are required: --seeds\n")
    for extra, expected in cases:
        assert main(["sweep", str(path), "--seeds", "1", "--out", str(out), *extra]) == 2, extra
        err = capsys.readouterr().err
        assert expected in err and err.count("\n") == 1, err
    assert not out.exists()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x.txt").write_text("keep")
    assert main(["sweep", str(path), "--seeds", "1", "--out", str(tmp_path / "other")]) == 2
    assert "holds no sweep.json" in capsys.readouterr().err


def test_ray_backend_without_ray_is_one_line(write_config, fake_registry, tmp_path, capsys,
                                             monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    out = tmp_path / "sweep"
    assert main(["sweep", str(write_config(CONFIG)), "--seeds", "1", "--backend", "ray", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert err == "devstages: --backend: ray: Ray is not installed; install the extra: " \
                  "pip install 'devstages[ray]'\n"
    assert not out.exists()


def test_relative_out_folder_and_one_blas_thread_per_run(write_config, fake_registry, tmp_path,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", str(write_config(CONFIG)), "--seeds", "1", "--out", "rel",
                 "--quiet"]) == 0
    s = sweep_json(tmp_path / "rel")
    assert [r["status"] for r in s["runs"]] == ["passed"]
    # multi-threaded BLAS sums in another order: each run gets one thread, so a run's metrics
    # do not depend on the machine (Ray's workers have one too)
    from devstages.sweep.task import BLAS_THREAD_VARIABLES, _child_env

    env = _child_env({"sys_path": []})
    assert all(env[name] == "1" for name in BLAS_THREAD_VARIABLES)


ORPHANING_PARENT = """
import pickle, sys, time
sys.path.insert(0, {tests!r})
from devstages.sweep import task
payload = pickle.load(open(sys.argv[1], "rb"))
process = task.start(sys.argv[2], payload)
print(process.pid, flush=True)
time.sleep(120)
"""


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:  # a zombie nobody reaps (PID 1 in a container may not) has ended too
        return "\nState:\tZ" in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True


def test_a_run_whose_parent_dies_stops_cleanly(write_config, fake_registry, tmp_path):
    """A SIGKILLed sweep or a lost Ray worker leaves no run going on unseen: the run sees its
    parent go, stops as on Ctrl-C (its summary says interrupted); a scratch folder (Ray) that
    nobody will collect is removed."""
    import pickle

    from devstages.stages.registry import STAGES
    from devstages.sweep.plan import build_plan
    from devstages.sweep.task import stage_table_strings, task_payload

    spec = build_plan(write_config(SLOW), 1, ["stages.sleeper.params.messages=2000"]).runs[0]
    payload = task_payload(spec, stage_table_strings(STAGES))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    parents, folders = [], {}
    for scratch in (False, True):
        (tmp_path / f"payload-{scratch}").write_bytes(
            pickle.dumps(dict(payload, scratch=scratch)))
        folders[scratch] = tmp_path / f"task-{scratch}"
        parents.append(subprocess.Popen(
            [sys.executable, "-c", ORPHANING_PARENT.format(tests=str(TESTS)),
             str(tmp_path / f"payload-{scratch}"), str(folders[scratch])],
            env=env, stdout=subprocess.PIPE, text=True))
    runs = [int(p.stdout.readline()) for p in parents]
    deadline = time.monotonic() + 60
    while not all((f / "run" / "summary.json").is_file() for f in folders.values()):
        assert time.monotonic() < deadline, "the runs did not start"
        time.sleep(0.05)
    for parent in parents:
        parent.kill()
        parent.wait()
    deadline = time.monotonic() + 30
    while not all(_gone(pid) for pid in runs):
        assert time.monotonic() < deadline, "a run went on after its parent died"
        time.sleep(0.1)
    summary = json.loads((folders[False] / "run" / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert not folders[True].exists()


def test_progress_lines_count_and_estimate_the_time_left(monkeypatch):
    import io

    from devstages.sweep import driver

    clock = [100.0]
    monkeypatch.setattr(driver.time, "monotonic", lambda: clock[0])
    stream = io.StringIO()
    progress = driver.SweepProgress(10, stream=stream, heartbeat_s=30.0)
    assert progress.status(0, 2, 0) == "done 0/10, running 2, failed 0; time left unknown"
    clock[0] += 20.0
    progress.finished_here = 2  # 2 runs in 20 s: 8 left take 80 s at that rate
    assert progress.status(2, 2, 1) == "done 2/10, running 2, failed 1; about 80 s left"
    assert not progress.due()  # a heartbeat line every 30 s without a finished run
    clock[0] += 580.0  # 2 in 600 s: 2400 s left
    assert progress.status(2, 2, 1).endswith("about 40 min 00 s left")
    assert progress.due()
    progress.line("x")
    assert not progress.due() and stream.getvalue() == "x\n"


def test_abandoned_scratch_folders_are_removed_and_live_ones_kept(tmp_path):
    """A worker killed mid-task leaves its scratch folder; the next task (or the sweep's end)
    removes it because no one holds its lock. A running task's folder stays."""
    from devstages.sweep import task

    dead, live, unlocked = (tmp_path / f"{task.SCRATCH_PREFIX}{n}" for n in ("a", "b", "c"))
    for folder in (dead, live, unlocked):
        (folder / "run").mkdir(parents=True)
    (dead / task.SCRATCH_LOCK).touch()
    (live / task.SCRATCH_LOCK).touch()
    holder = subprocess.Popen([sys.executable, "-c",
                               "import fcntl, sys, time\n"
                               f"f = open({str(live / task.SCRATCH_LOCK)!r}, 'rb')\n"
                               "fcntl.flock(f, fcntl.LOCK_EX)\n"
                               "print('held', flush=True)\n"
                               "time.sleep(60)\n"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert task.remove_abandoned_scratch(tmp_path) == [dead]
        assert not dead.exists() and live.is_dir() and unlocked.is_dir()
    finally:
        holder.kill()
        holder.wait()
    assert task.remove_abandoned_scratch(tmp_path) == [live]  # its owner is gone now
