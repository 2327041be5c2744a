"""The imitate-task stage (D5.2 Table 1, last row): reproduce a demonstrated object task."""

from devstages.stages.imitate_task.params import ImitateTaskParams
from devstages.stages.imitate_task.stage import ImitateTaskStage

__all__ = ["ImitateTaskParams", "ImitateTaskStage"]
