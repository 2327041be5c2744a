"""The explicit table of built-in stages: registered name -> "module:Class" (imported lazily).

Stages from elsewhere need no change here: an installed package registers its stages under the
entry-point group `devstages.stages`, and a config may name any class as
`stage: package.module:Class` (docs/writing-a-stage.md). `devstages stages` lists every stage
with where it comes from.
"""

from __future__ import annotations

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

# the shipped table, so a listing can tell built-in entries from ones a test or a user adds at
# run time (STAGES[name] = SomeStage)
_SHIPPED = dict(STAGES)


def stage_sources() -> dict:
    """name -> [Source, ...] (the one in use first): built-ins (and names registered at run
    time), then installed entry points of `devstages.stages`."""
    from devstages.core import plugins

    return plugins.merged_sources(STAGES, plugins.STAGE_GROUP,
                                  plugins.builtin_origin(_SHIPPED))


def stage_table() -> dict:
    """name -> "module:Class" or class, for every usable registered name (what a config may
    write as `stage:` besides a 'package.module:Class')."""
    return {name: sources[0].target for name, sources in stage_sources().items()
            if not sources[0].shadowed_by}


def resolve_stage(name: str, table: dict | None = None):
    """(Stage class, Source) for a registered name or 'package.module:Class', checked against
    the stage contract. KeyError for an unknown name; PluginError (one line) for a name that
    does not import or a class that breaks the contract."""
    from devstages.core import plugins
    from devstages.core.contract import stage_contract_problems

    if table is not None:
        sources = {n: [plugins.Source(n, t, "given table")] for n, t in table.items()}
    else:
        sources = stage_sources()
    return plugins.resolve(name, sources, "stage", stage_contract_problems)


def stage_class(name: str, table: dict | None = None):
    """Import and return the Stage class registered under `name` (or named 'module:Class')."""
    from devstages.core import plugins

    target = (table if table is not None else STAGES).get(name)
    if target is None:
        if plugins.is_class_path(name):
            return plugins.import_target(name)
        return resolve_stage(name)[0]
    if not isinstance(target, str):
        return target
    return plugins.import_target(target)
