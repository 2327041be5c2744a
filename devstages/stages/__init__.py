"""The built-in stages, one package each (`devstages.stages.<name>`), and their registry.

Modules that moved keep their old import paths: a lab's code written against
`devstages.stages.imitate_task_params` or `devstages.stages.grasp_bench` still imports (the
module it gets is the new one). New code imports the new paths."""

from __future__ import annotations

from devstages.moved_modules import register

# old module path -> where that module lives now
MOVED_MODULES: dict[str, str] = {
    "devstages.stages.arm_head_params": "devstages.stages.arm_head_map.params",
    "devstages.stages.arm_head_plots": "devstages.stages.arm_head_map.plots",
    "devstages.stages.arm_head_sensing": "devstages.stages.arm_head_map.sensing",
    "devstages.stages.arm_head_trials": "devstages.stages.arm_head_map.trials",
    "devstages.stages.near_space_explore": "devstages.stages.near_space_map.explore",
    "devstages.stages.near_space_calibrate": "devstages.stages.near_space_map.calibrate",
    "devstages.stages.near_space_trials": "devstages.stages.near_space_map.trials",
    "devstages.stages.near_space_plot": "devstages.stages.near_space_map.plots",
    "devstages.stages.grasp_bench": "devstages.grasping.bench",
    "devstages.stages.grasp_servo": "devstages.grasping.servo",
    "devstages.stages.visual_grasp_plots": "devstages.stages.visual_grasp.plots",
    "devstages.stages.reach_game": "devstages.stages.imitate_reach.game",
    "devstages.stages.reach_game_body": "devstages.stages.imitate_reach.body",
    "devstages.stages.reach_game_scoring": "devstages.stages.imitate_reach.scoring",
    "devstages.stages.imitate_task_keepout": "devstages.stages.imitate_task.keepout",
    "devstages.stages.imitate_task_params": "devstages.stages.imitate_task.params",
    "devstages.stages.imitate_task_pick": "devstages.stages.imitate_task.pick",
    "devstages.stages.imitate_task_planning": "devstages.stages.imitate_task.planning",
    "devstages.stages.imitate_task_plot": "devstages.stages.imitate_task.plots",
    "devstages.stages.imitate_task_region": "devstages.stages.imitate_task.region",
    "devstages.stages.imitate_task_scoring": "devstages.stages.imitate_task.scoring",
    "devstages.stages.imitate_task_turns": "devstages.stages.imitate_task.turns",
    "devstages.stages.scene_checks": "devstages.config.scene_checks",
}


register(MOVED_MODULES)
