"""The explicit table of built-in stages: registered name -> "module:Class" (imported lazily)."""

from __future__ import annotations

import importlib

STAGES: dict[str, str] = {
    "vergence": "devstages.stages.vergence:VergenceStage",
    "arm_head_map": "devstages.stages.arm_head_map:ArmHeadMapStage",
    "reaching_study": "devstages.stages.reaching_study:ReachingStudyStage",
    "observe_task": "devstages.stages.observe_task:ObserveTaskStage",
}


def stage_class(name: str, table: dict[str, str] | None = None):
    """Import and return the Stage class registered under `name`."""
    target = (table or STAGES)[name]
    if not isinstance(target, str):
        return target
    module_name, _, class_name = target.partition(":")
    return getattr(importlib.import_module(module_name), class_name)
