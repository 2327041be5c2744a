"""Parameters of stage `visual_grasp`: the visual servo's, the two paired open-loop baselines and
the held-out evaluation of what the Jacobian memory learned."""

from __future__ import annotations

from dataclasses import dataclass

from devstages.core.stage import param
from devstages.grasping.params import ServoParams, bench_problems


@dataclass(frozen=True)
class VisualGraspParams(ServoParams):
    trials: int = param(20, min=1, max=10000,
                        help="randomized training placements (each perceived by the robot); "
                             "every grasp refines the Jacobian memory")
    compare_open_loop: bool = param(True, help="also run the open-loop grasp aimed through the "
                                               "arm-head map on each placement (D5.2's "
                                               "comparison)")
    compare_model_open_loop: bool = param(True, help="also run the open-loop grasp aimed at the "
                                                     "servo's own target (the self-calibrated "
                                                     "stereo point) through the robot's own arm "
                                                     "model on each placement (the strong "
                                                     "baseline)")
    heldout_placements: int = param(3, min=0, max=1000,
                                    help="fixed placements, drawn apart from the training ones, "
                                         "grasped once at every checkpoint with the memory "
                                         "frozen (0: no held-out evaluation)")
    learning_checkpoints: tuple[int, ...] = param(
        (0, 5, 10, 20), max=10000, help="training grasps after which the memory is frozen and evaluated on "
                             "the held-out placements (0: no memory; each at most `trials`)")


def visual_grasp_problems(params: VisualGraspParams, scene, robot) -> list[tuple[str, str]]:
    problems = bench_problems(params, scene, robot)
    if params.heldout_placements > 0:
        marks = params.learning_checkpoints
        if len(marks) < 2:
            problems.append(("learning_checkpoints", "needs at least two checkpoints (the "
                                                     "first and the last are compared)"))
        if list(marks) != sorted(set(marks)) or any(m < 0 for m in marks):
            problems.append(("learning_checkpoints", f"{list(marks)} must be distinct, "
                                                     "non-negative and increasing"))
        if marks and max(marks) > params.trials:
            problems.append(("learning_checkpoints", f"{max(marks)} is more training grasps "
                                                     f"than trials ({params.trials})"))
    return problems
