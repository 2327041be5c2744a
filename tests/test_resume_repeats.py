"""A resumed stage repeats the run from scratch exactly: every stage starts on a fresh
simulation (world.reset rebuilds it: Bullet keeps state a teleport does not clear) at the time it
started at in the run being resumed (the clock carries over)."""

import json
from dataclasses import dataclass

import numpy as np

from devstages.cli import main
from devstages.core.stage import Stage, param

CONFIG = """
name: repeats
seed: 3
robot: baltazar
scene:
  image: {width_px: 32, height_px: 24}
  objects:
    - {name: ball, shape: sphere, colour: red, size_m: 0.05, position_m: [0.30, -0.10, 0.0]}
    - {name: box, shape: box, colour: green, size_m: 0.04, position_m: [0.36, 0.05, 0.0]}
stages:
  - {stage: sweeper, name: first}
  - {stage: sweeper, name: second}
"""


@dataclass(frozen=True)
class SweeperParams:
    steps: int = param(600, min=1, help="physics steps of the sweep")


class SweeperStage(Stage):
    """Hides an object a moment, puts it back, sweeps the forearm through the objects; reports
    where they ended (full precision) and when the stage started."""

    name = "sweeper"
    Params = SweeperParams
    default_gate = {"steps": {"min": 1}}

    @classmethod
    def metric_names(cls, params):
        return ("start_time_s", "ball_x_m", "ball_y_m", "box_x_m", "box_y_m", "steps")

    def run(self, ctx, attempt):
        world = ctx.world
        start = world.time_s
        world.experimenter.hide("ball")
        world.step(100)
        world.experimenter.place("ball", world.experimenter.resting_position_m("ball", 0.31, -0.08))
        for k in range(self.params.steps):
            world.command_joints("arm", np.array([0.2 + 0.6 * np.sin(k / 80), 0.9, 0.0, 0.4,
                                                  0.0, 0.0]))
            world.step(1)
        ball, box = (self._measure(world, n) for n in ("ball", "box"))
        return {"start_time_s": start, "ball_x_m": ball[0], "ball_y_m": ball[1],
                "box_x_m": box[0], "box_y_m": box[1], "steps": float(self.params.steps)}

    @staticmethod
    def _measure(world, name):
        return [float(v) for v in world.truth.object_position(name)]


def _second(out):
    return json.loads((out / "summary.json").read_text())["stages"][1]


def test_a_resumed_stage_repeats_the_run_from_scratch(write_config, monkeypatch, tmp_path):
    from devstages.stages import registry

    monkeypatch.setitem(registry.STAGES, "sweeper", SweeperStage)
    config = write_config(CONFIG)
    scratch, resumed = tmp_path / "scratch", tmp_path / "resumed"
    assert main(["run", str(config), "--out", str(scratch), "--quiet"]) == 0
    # the same run stopped after its first stage, then resumed
    resumed.mkdir()
    for name in ("config.yaml", "run.mcap"):
        (resumed / name).write_bytes((scratch / name).read_bytes())
    summary = json.loads((scratch / "summary.json").read_text())
    summary["stages"] = summary["stages"][:1]
    (resumed / "summary.json").write_text(json.dumps(summary))
    assert main(["run", str(config), "--resume", str(resumed), "--quiet"]) == 0
    a, b = _second(scratch), _second(resumed)
    assert b.get("resumed") is None and a["metrics"]["start_time_s"] > 2.0
    assert a["metrics"] == b["metrics"]
    moved = np.hypot(a["metrics"]["box_x_m"] - 0.36, a["metrics"]["box_y_m"] - 0.05)
    assert moved > 0.01 or abs(a["metrics"]["ball_y_m"] + 0.08) > 0.01  # the sweep hit something
