"""observe_task's pooled metrics (no simulator): the same-colour figures are measured, not
assumed, so a run without painted demonstrations fails its `objects_sharing_colour` gate."""

from devstages.imitation.scoring import DemoScore
from devstages.stages.observe_task.metrics import observe_metrics
from devstages.stages.observe_task.stage import ObserveTaskStage


def _demo(painted: bool, correct: int, judged: int, error_deg: float):
    score = DemoScore(relations_correct=correct, relations_judged=judged, near_correct=1,
                      near_judged=2)
    return (score, [True], {"painted": painted, "viewpoint_error_deg": error_deg,
                            "viewpoint_frames": 40, "objects_sharing_colour": 2 if painted else 1})


def test_same_colour_figures_come_from_the_painted_demonstrations_only():
    m = observe_metrics([_demo(False, 10, 10, 0.5), _demo(True, 6, 10, 1.5)], images=0)
    assert m["objects_sharing_colour"] == 2 and m["same_colour_demonstrations"] == 1
    assert m["same_colour_relation_accuracy"] == 0.6
    assert m["relation_accuracy"] == 0.8
    assert m["viewpoint_error_deg"] == 1.0 and m["viewpoint_error_max_deg"] == 1.5
    assert m["near_margin_relations"] == 4 and m["near_margin_accuracy"] == 0.5


def test_without_painted_demonstrations_the_default_gate_fails():
    m = observe_metrics([_demo(False, 10, 10, 0.5)], images=0)
    assert m["objects_sharing_colour"] == 1
    assert m["objects_sharing_colour"] < ObserveTaskStage.default_gate["objects_sharing_colour"]["min"]
