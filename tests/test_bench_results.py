"""`devstages bench` keeps what it measured as a results file (every gate metric and claim with
its spread over seeds, its gate and the command that measures it again, the timing and the
per-stage floor) and generates the page from that file alone."""

import json
import shutil
import subprocess

import fake_stages
import pytest
from fake_stages import registered_stages

from devstages.bench import runner
from devstages.bench.results_page import git_commit, render
from devstages.cli import main

CONFIG = """
name: tiny
seed: 5
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: 0.6, noise: 0.3}
  - stage: claimer
    params: {holds_below_cm: 0.9}
  - stage: wiggle
    params: {steps: 40}
"""


@pytest.fixture(scope="module")
def benched(tmp_path_factory):
    """The tiny curriculum benched over 3 seeds, 2 at a time: (config, page, results file)."""
    tmp = tmp_path_factory.mktemp("bench")
    config = tmp / "tiny.yaml"
    config.write_text(CONFIG)
    page = tmp / "docs" / "results.md"
    with registered_stages(fake_stages.TABLE):
        assert main(["bench", "--config", str(config), "--curricula-only", "--seeds", "3",
                     "--workers", "2", "--results", str(page)]) == 0
    return config, page, json.loads(page.with_suffix(".json").read_text())


def test_results_file_holds_each_gate_metric_with_its_spread_gate_and_command(benched):
    config, _, data = benched
    [group] = data["groups"]
    command = f"devstages bench --config {config} --curricula-only --seeds 3"
    assert group["command"] == command
    assert group["measure"] == {"kind": "curriculum", "config": str(config.resolve()),
                                "seeds": [5, 6, 7]}
    error = group["figures"]["tiny_stage_claimer_error_cm"]
    assert error["kind"] == "gate" and error["gate"] == {"max": 2.0} and error["worse"] == "higher"
    assert error["seeds"] == [5, 6, 7] and error["n"] == 3 and error["command"] == command
    assert len(set(error["values"])) == 3  # the seeds differ, so the spread is a real one
    assert error["value"] == error["values"][0]
    assert error["min"] == min(error["values"]) < error["median"] < error["max"]
    score = group["figures"]["tiny_stage_learner_score"]
    assert score["gate"] == {"min": 0.5} and score["worse"] == "lower"
    assert group["figures"]["tiny_passed"]["values"] == [1.0, 1.0, 1.0]
    claim = group["claims"]["tiny_stage_claimer_claim_small_error"]
    assert claim["holds"] == [v < 0.9 for v in claim["values"]] == [True] * 3
    assert claim["values"] == error["values"]  # the claim's measured value, per seed
    cpu = group["figures"]["tiny_run_cpu_s"]
    assert cpu["kind"] == "reported" and cpu["seeds"] == [5] and cpu["value"] > 0


def test_floor_counts_the_pairs_and_steps_the_world_did(benched):
    _, _, data = benched
    [group] = data["groups"]
    [floor] = group["floors"]
    rows = {r["stage"]: r for r in floor["stages"]}
    # wiggle: 40 control steps of 4 physics steps, a look every 10th
    assert (rows["wiggle"]["physics_steps"], rows["wiggle"]["stereo_pairs"]) == (160, 4)
    assert (rows["learner"]["physics_steps"], rows["learner"]["stereo_pairs"]) == (0, 0)
    pair_ms, step_ms = floor["stereo_pair_cpu_ms"], floor["physics_step_cpu_ms"]
    assert pair_ms > 0 and step_ms > 0
    assert rows["wiggle"]["floor_s"] == pytest.approx((4 * pair_ms + 160 * step_ms) / 1e3)
    assert rows["wiggle"]["cpu_over_floor_ratio"] == pytest.approx(
        rows["wiggle"]["cpu_s"] / rows["wiggle"]["floor_s"])
    assert group["figures"]["tiny_stage_wiggle_physics_steps"]["value"] == 160


def test_page_is_generated_from_the_results_file(benched):
    config, page, data = benched
    text = page.read_text()
    assert text == render(data)  # the file is the one source of the page
    assert f"## `devstages bench --config {config} --curricula-only --seeds 3`" in text
    assert "| figure | value | median | min | max | n | gate |" in text
    error = data["groups"][0]["figures"]["tiny_stage_claimer_error_cm"]
    assert (f"| `tiny_stage_claimer_error_cm` | {error['value']:.4g} | {error['median']:.4g} | "
            f"{error['min']:.4g} | {error['max']:.4g} | 3 | max 2 |") in text
    assert "| `tiny_stage_claimer_claim_small_error` | the error is small | yes | 3 of 3 |" in text
    assert "| stage | CPU s | stereo pairs | physics steps | floor s | CPU / floor |" in text
    assert "| wiggle | " in text and " | 4 | 160 | " in text
    assert "- cpu: " in text and "- pybullet: " in text
    assert f"--seeds 3 --results {page}`" in text


def test_scheduler_records_each_stage_cost_without_touching_its_metrics(write_config,
                                                                        fake_registry, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet"]) == 0
    stages = {s["name"]: s for s in json.loads((out / "summary.json").read_text())["stages"]}
    assert (stages["wiggle"]["stereo_pairs"], stages["wiggle"]["physics_steps"]) == (4, 160)
    assert (stages["claimer"]["stereo_pairs"], stages["claimer"]["physics_steps"]) == (0, 0)
    assert set(stages["wiggle"]["metrics"]) == {"mean_abs_joint_rad", "mean_pixel"}


def test_world_counts_survive_a_reset_and_ignore_the_clock():
    from pathlib import Path

    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    robot = Path(runner.REPO_ROOT) / "robots" / "hoap2_arm"
    with World.open(SceneConfig(table=False, objects=()), robot, seed=0) as world:
        world.continue_clock(1000)
        world.step(7)
        world.render_eyes()
        world.reset(3)
        world.step(2)
        assert (world.physics_steps_simulated, world.stereo_pairs_rendered) == (9, 1)
        assert world.steps_done == 1009


def test_area_figures_are_grouped_under_their_own_command(monkeypatch):
    class World:
        @staticmethod
        def figures():
            return {"render_ms_per_stereo_pair": 11.0}

    asked = []
    monkeypatch.setattr(runner.importlib, "import_module",
                        lambda name: asked.append(name) or World)
    monkeypatch.delenv("DEVSTAGES_BENCH_QUICK", raising=False)
    [group] = runner.collect_groups(None, only_areas=("world",))
    assert asked == ["devstages.bench.world"]
    assert group["command"] == "devstages bench --area world"
    assert group["measure"] == {"kind": "area", "area": "world", "curricula": []}
    figure = group["figures"]["render_ms_per_stereo_pair"]
    assert figure["value"] == 11.0 and figure["kind"] == "reported"
    assert "bench_world_wall_s" in group["figures"]


def test_commit_is_unknown_outside_a_checkout_and_dirty_with_changes(tmp_path):
    assert git_commit(tmp_path) == "unknown"
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(tmp_path)]
    subprocess.run(git + ["init", "-q"], check=True)
    (tmp_path / "f.txt").write_text("a")
    subprocess.run(git + ["add", "f.txt"], check=True)
    subprocess.run(git + ["commit", "-q", "-m", "m"], check=True)
    head = subprocess.run(git + ["rev-parse", "HEAD"], check=True, capture_output=True,
                          text=True).stdout.strip()
    assert git_commit(tmp_path) == head
    (tmp_path / "f.txt").write_text("b")
    assert git_commit(tmp_path) == f"{head} (dirty)"
