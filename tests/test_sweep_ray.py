"""devstages sweep on a local Ray of 2 CPUs: the same tiny sweep as the local backend, with the
run folders brought back from the tasks' scratch folders, and a lost worker's run retried once.
CI installs the `ray` extra (.ci/run); without Ray these tests skip."""

import json
import sys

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
    # every run's exiter kills its Ray worker the first time: Ray runs the task again
    assert main(["sweep", str(path), "--seeds", "1", "--backend", "ray", "--out",
                 str(out)]) == 0
    s = json.loads((out / "sweep.json").read_text())
    assert [r["status"] for r in s["runs"]] == ["passed"]
    assert sorted(p.name for p in markers.iterdir()) == ["killed-0"]  # killed once, then ran
