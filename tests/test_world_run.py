"""A small run that drives the real world: the log holds robot state, link poses and images in
Foxglove's conventions, and the same seed gives the same trajectories."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from devstages.cli import main
from devstages.record.images import decode_image
from devstages.record.reader import read_log

CONFIG = """
name: wig
seed: 1
robot: baltazar
scene: {image: {width_px: 64, height_px: 48}}
log: {image_hz: 5, state_hz: 20, tf_hz: 5}
stages:
  - stage: wiggle
"""
MCAPCHECK = Path(__file__).resolve().parents[2] / "shared" / "tools" / "mcapcheck" / "mcapcheck"


@pytest.fixture
def world_run(write_config, fake_registry, tmp_path):
    def run(name="run", seed=1):
        out = tmp_path / name
        assert main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet",
                     "--seed", str(seed)]) == 0
        return out
    return run


def test_log_has_state_poses_and_images(world_run):
    out = world_run()
    log = read_log(out / "run.mcap")
    assert log.complete
    assert log.topics["/robot/tf"] == "foxglove.FrameTransforms"
    assert log.topics["/wiggle/eyes/left"] == "foxglove.CompressedImage"
    states = log.on("/robot/joint_state")
    assert len(states) >= 15  # 20 Hz over about a simulated second
    arm = next(g for g in states[-1].data["groups"] if g["name"] == "arm")
    assert len(arm["joints"]) == len(arm["position"]) == 6
    image = decode_image(log.on("/wiggle/eyes/left")[0].data)
    assert image.shape == (48, 64, 3)


def test_same_seed_same_robot_trajectory(world_run):
    a, b, c = world_run("a"), world_run("b"), world_run("c", seed=2)
    states = [[m.data for m in read_log(out / "run.mcap").on("/robot/joint_state")]
              for out in (a, b, c)]
    assert states[0] == states[1]
    assert states[0] != states[2]
    metrics = [json.loads((out / "summary.json").read_text())["stages"][0]["metrics"]
               for out in (a, b)]
    assert metrics[0] == metrics[1]


def test_verify_with_the_world(world_run, capsys):
    out = world_run()
    assert main(["replay", str(out / "run.mcap"), "--verify"]) == 0
    assert "verify: MATCH" in capsys.readouterr().out


@pytest.mark.skipif(not MCAPCHECK.exists() or shutil.which("npm") is None,
                    reason="the shared mcapcheck tool (node + npm) is not available")
def test_reference_reader_accepts_the_log(world_run):
    out = world_run()
    done = subprocess.run([str(MCAPCHECK), str(out / "run.mcap"), "--all"], capture_output=True,
                          text=True, timeout=300, env={**os.environ})
    if done.returncode == 2 and "npm ci failed" in done.stderr:
        pytest.skip("mcapcheck could not install its npm packages here")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "RESULT: OK" in done.stdout
