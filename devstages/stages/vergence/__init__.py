"""The vergence stage (D5.2 Table 1, first row): verge both eyes on a held target from pixels."""

from devstages.stages.vergence.stage import VergenceParams, VergenceStage

__all__ = ["VergenceParams", "VergenceStage"]
