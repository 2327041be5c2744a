"""The explicit table of built-in stages: registered name -> "module:Class" (imported lazily).

Stages from elsewhere need no change here: an installed package registers its stages under the
entry-point group `devstages.stages`, and a config may name any class as
`stage: package.module:Class` (docs/writing-a-stage.md). `devstages stages` lists every stage
with where it comes from.
"""

from __future__ import annotations

from devstages.core import plugins

STAGES: dict[str, str] = {
    "vergence": "devstages.stages.vergence:VergenceStage",
    "arm_head_map": "devstages.stages.arm_head_map:ArmHeadMapStage",
    "reaching_study": "devstages.stages.reaching_study:ReachingStudyStage",
    "near_space_map": "devstages.stages.near_space_map:NearSpaceMapStage",
    "reach": "devstages.stages.reach:ReachStage",
    "visual_grasp": "devstages.stages.visual_grasp:VisualGraspStage",
    "imitate_reach": "devstages.stages.imitate_reach:ImitateReachStage",
    "observe_task": "devstages.stages.observe_task:ObserveTaskStage",
    "imitate_task": "devstages.stages.imitate_task:ImitateTaskStage",
}


def _stage_contract(cls) -> list[str]:
    from devstages.core.contract import stage_contract_problems

    return stage_contract_problems(cls)


# STAGES[name] = SomeStage registers one at run time; a listing tells it from the shipped ones
REGISTRY = plugins.Registry("stage", plugins.STAGE_GROUP, STAGES, _stage_contract)


def stage_sources() -> dict:
    """name -> [Source, ...] (the one in use first): built-ins (and names registered at run
    time), then installed entry points of `devstages.stages`."""
    return REGISTRY.sources()


def stage_table() -> dict:
    """name -> "module:Class" or class, for every usable registered name (what a config may
    write as `stage:` besides a 'package.module:Class')."""
    return REGISTRY.in_use()


def resolve_stage(name: str, table: dict | None = None):
    """(Stage class, Source) for a registered name or 'package.module:Class', checked against
    the stage contract. KeyError for an unknown name; PluginError (one line) for a name that
    does not import or a class that breaks the contract."""
    return REGISTRY.resolve(name, table)


def stage_class(name: str, table: dict | None = None):
    """Import and return the Stage class registered under `name` (or named 'module:Class')."""
    return REGISTRY.load(name, table)
