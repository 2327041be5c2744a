"""devstages sweep on a local Ray of 2 CPUs: the same tiny sweep as the local backend, with the
run folders brought back from the tasks' scratch folders, and a lost worker's run retried once.
CI installs the `ray` extra (.ci/run); without Ray these tests skip."""

import csv
import json
import sys
from pathlib import Path

import pytest

from devstages.cli import main

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'devstages[ray]'; "
                          ".ci/run installs it)")

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from test_sweep import CONFIG  # noqa: E402


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray of 2 CPUs for the module (starting one costs a few seconds)."""
    from devstages.sweep.ray_backend import _runtime_env

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False,
             runtime_env=_runtime_env())
    yield
    ray.shutdown()


def test_grid_by_seeds_on_ray(write_config, fake_registry, tmp_path, local_ray, capsys):
    path = write_config(CONFIG)
    out = tmp_path / "ray"
    code = main(["sweep", str(path), "--seeds", "2", "--grid",
                 "stages.learner.params.rate=0.1,0.3", "--backend", "ray", "--out", str(out)])
    assert "ray (local Ray), 2 task(s) at once" in capsys.readouterr().err
    s = json.loads((out / "sweep.json").read_text())
    assert s["runs_finished"] == 4 and s["status"] == "done"
    assert code == (0 if s["runs_passed"] == 4 else 1)
    runs = {(r["point"]["stages.learner.params.rate"], r["seed"]): r for r in s["runs"]}
    assert sorted(runs) == [(0.1, 0), (0.1, 1), (0.3, 0), (0.3, 1)]
    for r in s["runs"]:
        folder = out / "runs" / r["run_id"]
        assert (folder / "run.mcap").is_file() and (folder / "result.json").is_file()
        # it ran in a scratch folder of the task and came back, not in the sweep folder
        assert str(out) not in (folder / "output.log").read_text()
        assert not r["task_dir"].startswith(str(out)) and r["run_id"] in r["task_dir"]
        assert not Path(r["task_dir"]).exists()  # the scratch folder is cleared
        assert r["task_attempts"] == 1 and r["lost_workers"] == []
    assert (out / "plots" / "learner.score.png").is_file()
    # the same run here gives the same metrics as on Ray
    here = tmp_path / "here"
    main(["run", str(path), "--out", str(here), "--quiet", "--seed", "1",
          "--set", "stages.learner.params.rate=0.3"])
    summary = json.loads((here / "summary.json").read_text())
    assert [st["metrics"] for st in summary["stages"]] == \
        [st["metrics"] for st in runs[(0.3, 1)]["stages"]]


def test_a_lost_worker_has_its_run_retried_once(write_config, fake_registry, tmp_path,
                                                local_ray, capsys):
    markers = tmp_path / "markers"
    markers.mkdir()
    path = write_config(CONFIG + f"  - stage: exiter\n    params: {{mode: kill_parent_once, "
                        f"marker_dir: {str(markers)!r}}}\n")
    out = tmp_path / "sweep"
    # kill_parent_once kills its Ray worker the first time: the task is submitted again and
    # passes; kill_parent kills it every time: after the one retry it is recorded as lost
    assert main(["sweep", str(path), "--seeds", "1", "--backend", "ray", "--grid",
                 "stages.exiter.params.mode=kill_parent_once,kill_parent", "--out",
                 str(out)]) == 1
    s = json.loads((out / "sweep.json").read_text())
    once, always = s["runs"]
    assert (once["status"], always["status"]) == ("passed", "lost")
    assert sorted(p.name for p in markers.iterdir()) == ["killed-0"]  # killed once, then ran
    assert once["task_attempts"] == 2 and len(once["lost_workers"]) == 1
    assert once["lost_workers"][0].startswith("WorkerCrashedError")
    assert always["task_attempts"] == 2 and len(always["lost_workers"]) == 2
    assert always["error"].startswith("lost: WorkerCrashedError") and \
        always["exit_code"] is None
    err = capsys.readouterr().err
    assert f"{once['run_id']}: its worker was lost after" in err
    assert err.count("its worker was lost after") == 2, err  # one retry each, not more
    with open(out / "sweep.csv") as f:
        assert [row["task_attempts"] for row in csv.DictReader(f)] == ["2", "2"]
    # the killed workers could not remove their scratch folders: the sweep's end did
    import tempfile
    left = [p for run in (once, always)
            for p in Path(tempfile.gettempdir()).glob(f"devstages-sweep-{run['run_id']}-*")]
    assert left == []


def test_an_address_nothing_answers_is_one_line(write_config, fake_registry, tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "sweep"
    assert main(["sweep", str(write_config(CONFIG)), "--seeds", "1", "--backend", "ray",
                 "--address",
                 f"127.0.0.1:{port}", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"devstages: --address: 127.0.0.1:{port}: nothing answers there")
    assert err.count("\n") == 1 and not out.exists()


def test_ctrl_c_stops_a_ray_sweep_cleanly_and_it_resumes(write_config, fake_registry, tmp_path,
                                                          local_ray, capsys):
    """A real SIGINT to this process while a Ray task runs: the task is cancelled, the sweep
    records what finished (exit 130, no traceback), and the same command finishes the rest."""
    import os
    import signal
    import threading
    import time

    from test_sweep import SLOW

    out = tmp_path / "sweep"
    args = ["sweep", str(write_config(SLOW)), "--seeds", "1", "--grid",
            "stages.sleeper.params.messages=1,600", "--backend", "ray", "--out", str(out)]

    def interrupt_once_the_short_run_is_in():
        deadline = time.monotonic() + 60
        while not list(out.glob("runs/*/result.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # the long run (6 s) is going
        os.kill(os.getpid(), signal.SIGINT)

    # a shell's background job (CI run with '&') inherits SIGINT ignored: this test stands for a
    # terminal's Ctrl-C, so it gets the default handler back while it runs
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    threading.Thread(target=interrupt_once_the_short_run_is_in, daemon=True).start()
    try:
        assert main(args) == 130
    finally:
        signal.signal(signal.SIGINT, previous)
    err = capsys.readouterr().err
    assert "sweep interrupted" in err and "Traceback" not in err
    s = json.loads((out / "sweep.json").read_text())
    assert s["status"] == "interrupted"
    assert [r["point"]["stages.sleeper.params.messages"] for r in s["runs"]] == [1]
    assert main(args) == 0
    assert "1 finished earlier, 1 to run" in capsys.readouterr().err
    assert json.loads((out / "sweep.json").read_text())["runs_passed"] == 2
