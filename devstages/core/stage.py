"""The contract every stage implements; see docs/ARCHITECTURE.md."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, Mapping

# part of the plugin contract: a stage writes `from devstages.core.stage import Stage, param`
from devstages.param import param  # noqa: F401

if TYPE_CHECKING:
    from devstages.core.context import RunContext


class Stage:
    """One developmental stage. Subclasses set the class attributes and implement `run`."""

    name: ClassVar[str]
    Params: ClassVar[type]
    requires: ClassVar[tuple[str, ...]] = ()
    provides: ClassVar[tuple[str, ...]] = ()
    default_gate: ClassVar[Mapping[str, Mapping[str, float]]] = {}
    needs_world: ClassVar[bool] = True
    summary: ClassVar[str] = ""
    # True when the same stage object learns more on each attempt (babbles more samples), so a
    # retry can pass a gate the last attempt failed. False (the default): a retry only
    # re-measures with fresh random trials, a second draw at the gate rather than more
    # learning; validation warns when such a stage is given max_attempts > 1. A stage must
    # claim learning explicitly, so one that forgets to say gets the warning, not silent
    # gate-shopping.
    retry_keeps_learning: ClassVar[bool] = False
    # Every signal the stage logs with ctx.log, declared once: signal -> fields (name ->
    # "number" | "integer" | "string" | "boolean", a nested mapping, or a one-item list; a name
    # ending in "?" may be absent). See devstages.topic_schema.message_schema.
    topics: ClassVar[Mapping[str, Mapping[str, Any]]] = {}
    # What the stage uses of the robot, by the names of docs/robots.md: {"groups": (...),
    # "tips": (...), "cameras": (...), "touch": (...)}. Validation refuses a robot.yaml that
    # lacks one, naming robot.yaml and the key, before anything runs.
    robot_needs: ClassVar[Mapping[str, tuple[str, ...]]] = {}

    @classmethod
    def metric_names(cls, params: Any) -> tuple[str, ...]:
        """Every metric `run` returns for these params (gates are checked against it)."""
        raise NotImplementedError

    @classmethod
    def check_params(cls, params: Any, scene: Any, robot: Any) -> list[tuple[str, str]]:
        """Problems that types and ranges cannot express (across fields, against the scene
        config or the robot's description `devstages.sim.robot_spec.RobotSpec`: joint names,
        group sizes), as (param field, message); the loader reports each as bad input before
        anything runs."""
        return []

    @classmethod
    def metric_help(cls) -> Mapping[str, str]:
        """Optional one-line descriptions of metrics (pattern names allowed)."""
        return {}

    def __init__(self, params: Any, ctx: "RunContext") -> None:
        self.params = params

    def run(self, ctx: "RunContext", attempt: int) -> dict[str, float]:
        raise NotImplementedError
