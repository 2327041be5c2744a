"""The observe-task stage (D5.2 Table 1): watch a demonstrator move objects and describe the task."""

from devstages.stages.observe_task.stage import ObserveTaskParams, ObserveTaskStage

__all__ = ["ObserveTaskParams", "ObserveTaskStage"]
