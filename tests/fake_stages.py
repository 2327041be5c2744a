"""Small stages for testing the scheduler without a simulator."""

from __future__ import annotations

import json
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devstages.core.stage import Stage, param


@dataclass
class CounterProduct:
    kind = "counter_product"
    value: float

    def save(self, path: Path) -> Path:
        path = Path(path).with_suffix(".json")
        path.write_text(json.dumps({"value": self.value}))
        return path

    @classmethod
    def load(cls, path: Path) -> "CounterProduct":
        return cls(json.loads(Path(path).read_text())["value"])


@dataclass(frozen=True)
class LearnerParams:
    rate: float = param(0.3, min=0.0, help="score gained per attempt")
    noise: float = param(0.0, min=0.0, help="random score noise")
    label_list: tuple[str, ...] = param(("a",), help="unused list, for type tests")


class LearnerStage(Stage):
    """Its score grows with every attempt: a retry continues learning."""

    name = "learner"
    Params = LearnerParams
    provides = ("counter_product",)
    needs_world = False
    retry_keeps_learning = True
    default_gate = {"score": {"min": 0.5}}
    topics = {"trial": {"k": "integer", "attempt": "integer"}}

    @classmethod
    def metric_names(cls, params):
        return ("score", "samples")

    def __init__(self, params, ctx):
        super().__init__(params, ctx)
        self.score = 0.0
        self.samples = 0

    def run(self, ctx, attempt):
        for k in range(3):
            self.samples += 1
            ctx.log("trial", {"k": k, "attempt": attempt})
            ctx.progress(k + 1, 3, score=self.score)
        self.score += self.params.rate + self.params.noise * float(ctx.rng.random())
        ctx.provide("counter_product", CounterProduct(self.score))
        return {"score": self.score, "samples": float(self.samples)}


@dataclass(frozen=True)
class ConsumerParams:
    fail: bool = param(False, help="raise inside run (a crash)")


class ConsumerStage(Stage):
    name = "consumer"
    Params = ConsumerParams
    requires = ("counter_product",)
    needs_world = False
    default_gate = {"seen": {"min": 0.0}}

    @classmethod
    def metric_names(cls, params):
        return ("seen",)

    def run(self, ctx, attempt):
        if self.params.fail:
            raise RuntimeError("consumer crashed on purpose")
        return {"seen": ctx.products["counter_product"].value}


TABLE = {"learner": LearnerStage, "consumer": ConsumerStage}


@dataclass(frozen=True)
class WiggleParams:
    steps: int = param(60, min=1, help="control steps")
    amplitude_rad: float = param(0.3, unit="rad", help="random joint target spread")


class WiggleStage(Stage):
    """Moves the arm to random targets and looks: exercises the world and the image log."""

    name = "wiggle"
    Params = WiggleParams
    default_gate = {"mean_pixel": {"min": 1.0}}  # the eyes saw something
    topics = {"step": {"k": "integer"}}

    @classmethod
    def metric_names(cls, params):
        return ("mean_abs_joint_rad", "mean_pixel")

    def run(self, ctx, attempt):
        world = ctx.world
        group = world.groups["arm"]
        home = world.read_joints("arm")
        total, pixels = 0.0, []
        for k in range(self.params.steps):
            if k % 20 == 0:
                target = np.clip(home + ctx.rng.uniform(-1, 1, home.shape)
                                 * self.params.amplitude_rad, group.lower_rad, group.upper_rad)
                world.command_joints("arm", target)
            world.step(4)
            total += float(np.abs(world.read_joints("arm")).mean())
            if k % 10 == 0:
                images = world.render_eyes()
                ctx.log_images("eyes", images)
                pixels.append(float(np.mean([im.mean() for im in images.values()])))
            ctx.log("step", {"k": k})
        return {"mean_abs_joint_rad": total / self.params.steps,
                "mean_pixel": float(np.mean(pixels))}


TABLE["wiggle"] = WiggleStage


@dataclass(frozen=True)
class SleeperParams:
    messages: int = param(1000, min=1, help="messages to log")
    pause_s: float = param(0.01, min=0.0, unit="s", help="wall time between messages")


class SleeperStage(Stage):
    """Logs slowly, so a test can kill the run while it is writing."""

    name = "sleeper"
    Params = SleeperParams
    needs_world = False
    default_gate = {"done": {"min": 1.0}}
    topics = {"tick": {"i": "integer"}}

    @classmethod
    def metric_names(cls, params):
        return ("done",)

    def run(self, ctx, attempt):
        import time

        for i in range(self.params.messages):
            ctx.log("tick", {"i": i})
            time.sleep(self.params.pause_s)
        return {"done": 1.0}


TABLE["sleeper"] = SleeperStage


@dataclass(frozen=True)
class ExitParams:
    mode: str = param("none", choices=("none", "raise", "kill_self", "kill_parent_once",
                                       "fail", "kill_parent", "exit_0", "exit_message",
                                       "exit_1", "keyboard_interrupt"),
                      help="none: pass; raise: crash; kill_self: SIGKILL this process (a run "
                      "that is killed); fail: fail the gate; exit_0, exit_1, exit_message: "
                      "sys.exit(0), sys.exit(1), sys.exit('...'); keyboard_interrupt: raise "
                      "KeyboardInterrupt; "
                      "kill_parent_once: SIGKILL the parent process once (a lost worker), "
                      "remembered by a file in marker_dir; kill_parent: every time")
    marker_dir: str = param("", help="folder for kill_parent_once's marker file")


class ExitStage(Stage):
    """Ends its process the hard ways a sweep must survive."""

    name = "exiter"
    Params = ExitParams
    needs_world = False
    default_gate = {"alive": {"min": 1.0}}

    @classmethod
    def metric_names(cls, params):
        return ("alive",)

    def run(self, ctx, attempt):
        import os
        import signal

        import sys

        if self.params.mode == "raise":
            raise RuntimeError("exiter crashed on purpose")
        exits = {"exit_0": 0, "exit_1": 1, "exit_message": "exiter leaves on purpose"}
        if self.params.mode in exits:
            sys.exit(exits[self.params.mode])
        if self.params.mode == "keyboard_interrupt":
            raise KeyboardInterrupt
        if self.params.mode == "kill_self":
            os.kill(os.getpid(), signal.SIGKILL)
        if self.params.mode == "kill_parent_once":
            marker = Path(self.params.marker_dir) / f"killed-{ctx.run_seed}"
            if not marker.exists():
                marker.write_text(str(os.getppid()))
                os.kill(os.getppid(), signal.SIGKILL)
                os._exit(1)
        if self.params.mode == "kill_parent":
            os.kill(os.getppid(), signal.SIGKILL)
            os._exit(1)
        return {"alive": 0.0 if self.params.mode == "fail" else 1.0}


TABLE["exiter"] = ExitStage


@dataclass(frozen=True)
class NonFiniteParams:
    fine: float = param(1.0, help="the value of the one finite metric")


class NonFiniteStage(Stage):
    """Measures NaN, +inf and -inf (a measurement that found nothing, an error without bound)
    beside one finite metric: whether the gate, the log and its readers keep them as they are."""

    name = "nonfinite"
    Params = NonFiniteParams
    needs_world = False
    default_gate = {"fine": {"min": 0.5}}

    @classmethod
    def metric_names(cls, params):
        return ("nan_metric", "pos_inf", "neg_inf", "fine")

    def run(self, ctx, attempt):
        return {"nan_metric": float("nan"), "pos_inf": float("inf"), "neg_inf": float("-inf"),
                "fine": self.params.fine}


TABLE["nonfinite"] = NonFiniteStage


@contextmanager
def registered_stages(stages: dict):
    """Stages added to the registry for the block only (for module-scoped fixtures, which
    cannot use the function-scoped monkeypatch)."""
    from devstages.stages import registry

    saved = dict(registry.STAGES)
    registry.STAGES.update(stages)
    try:
        yield registry.STAGES
    finally:
        registry.STAGES.clear()
        registry.STAGES.update(saved)


@dataclass(frozen=True)
class ClaimerParams:
    holds_below_cm: float = param(0.5, unit="cm", help="the claim holds when the measured error "
                                  "is below this")


class ClaimerStage(Stage):
    """A study in miniature: a seeded error (it spreads over seeds), gated, and one claim about
    it written as a claims table beside the log, as the reaching study writes its own."""

    name = "claimer"
    Params = ClaimerParams
    needs_world = False
    default_gate = {"error_cm": {"max": 2.0}}

    @classmethod
    def metric_names(cls, params):
        return ("error_cm", "claims_held")

    def run(self, ctx, attempt):
        from devstages.metrics.claims import ClaimResult, ClaimsTable

        error_cm = float(ctx.rng.uniform(0.2, 0.8))
        row = ClaimResult(id="small_error", claim="the error is small", seed_words="small",
                          measure="error_cm below holds_below_cm", value=error_cm,
                          interval=(error_cm, error_cm),
                          holds=error_cm < self.params.holds_below_cm)
        table = ClaimsTable([row], title="a tiny study")
        table.save(ctx.out_dir / f"{ctx.label}_claims.json")
        return {"error_cm": error_cm, **table.metrics()}


TABLE["claimer"] = ClaimerStage
