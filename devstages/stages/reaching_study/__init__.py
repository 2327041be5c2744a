"""D5.2's section 2.4 reaching study: parameters, the measurement protocol (experiment),
per-set and Figure 4 analysis, the claims, the plots, and the stage that runs them."""

from devstages.stages.reaching_study.experiment import MovementScore, Trace
from devstages.stages.reaching_study.params import MovementSet, ReachingStudyParams
from devstages.stages.reaching_study.stage import ReachingStudyStage

__all__ = ["MovementScore", "MovementSet", "ReachingStudyParams", "ReachingStudyStage", "Trace"]
