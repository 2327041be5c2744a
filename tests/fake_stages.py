"""Small stages for testing the scheduler without a simulator."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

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
    default_gate = {"score": {"min": 0.5}}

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

    @classmethod
    def metric_names(cls, params):
        return ("seen",)

    def run(self, ctx, attempt):
        if self.params.fail:
            raise RuntimeError("consumer crashed on purpose")
        return {"seen": ctx.products["counter_product"].value}


TABLE = {"learner": LearnerStage, "consumer": ConsumerStage}
