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
    grid = ["--seeds", "2", "--grid", "stages.learner.params.rate=0.1,0.3"]
    out_ray, out_local = tmp_path / "ray", tmp_path / "local"
    code = main(["sweep", str(path), *grid, "--backend", "ray", "--out", str(out_ray)])
    assert "ray (local Ray), 2 task(s) at once" in capsys.readouterr().err
    assert main(["sweep", str(path), *grid, "--out", str(out_local)]) == code
    ray_s = json.loads((out_ray / "sweep.json").read_text())
    local_s = json.loads((out_local / "sweep.json").read_text())
    assert ray_s["runs_finished"] == 4 and ray_s["status"] == "done"
    # the same runs give the same metrics wherever they ran
    assert [(r["run_id"], r["status"], r["stages"]) for r in ray_s["runs"]] == \
        [(r["run_id"], r["status"], r["stages"]) for r in local_s["runs"]]
    for r in ray_s["runs"]:
        folder = out_ray / "runs" / r["run_id"]
        assert (folder / "run.mcap").is_file() and (folder / "result.json").is_file()
        # run in a scratch folder of the task, not in the sweep folder
        assert str(out_ray) not in (folder / "output.log").read_text()
    assert (out_ray / "plots" / "learner.score.png").is_file()


def test_a_lost_worker_has_its_run_retried_once(write_config, fake_registry, tmp_path,
                                                local_ray, capsys):
    markers = tmp_path / "markers"
    markers.mkdir()
    path = write_config(CONFIG + f"  - stage: exiter\n    params: {{mode: kill_parent_once, "
                        f"marker_dir: {str(markers)!r}}}\n")
    out = tmp_path / "sweep"
    # every run's exiter kills its Ray worker the first time: Ray runs the task again
    assert main(["sweep", str(path), "--seeds", "2", "--backend", "ray", "--out",
                 str(out)]) == 0
    s = json.loads((out / "sweep.json").read_text())
    assert [r["status"] for r in s["runs"]] == ["passed", "passed"]
    assert sorted(p.name for p in markers.iterdir()) == ["killed-0", "killed-1"]
