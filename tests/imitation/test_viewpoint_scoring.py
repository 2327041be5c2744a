"""Relations are scored with the demonstrator's true viewpoint, the robot's with its estimate:
a wrong estimate costs relation accuracy, a right one does not (plain numpy, no simulator)."""

import math
from types import SimpleNamespace

import numpy as np

from devstages.imitation.relations import ROBOT, Viewer
from devstages.imitation.scoring import SeenFrame, TruthFrame, score_demonstration

TRUE_YAW = math.radians(160.0)


def _layout() -> dict[str, np.ndarray]:
    """Three objects whose every relation is clear (1.5 cm or more from the 3 cm margin) from
    the true viewpoint: b 4.5 cm right of a and c 4.5 cm left of it, both 15 cm farther from the
    demonstrator. 20 degrees off either way, one of them moves 5 cm across: a relation flips."""
    forward = np.array([math.cos(TRUE_YAW), math.sin(TRUE_YAW)])
    left = np.array([-forward[1], forward[0]])
    centre = np.array([0.50, 0.08])
    where = {"a": (0.0, 0.0), "b": (-0.045, 0.15), "c": (0.045, 0.15)}
    return {n: np.array([*(centre + lat * left + dep * forward), 0.62])
            for n, (lat, dep) in where.items()}


LAYOUT = _layout()


def _score(seen_yaw_rad: float, near_m: float = 0.0):
    frames = 12
    truth = [TruthFrame(dict(LAYOUT), np.array([0.62, 0.0, 0.72]), {}, None)
             for _ in range(frames)]
    tracks = {i: (p.copy(), True, "static", "red") for i, p in enumerate(LAYOUT.values())}
    seen = [SeenFrame(tracks, None) for _ in range(frames)]
    key = SimpleNamespace(point=SimpleNamespace(frame=6, index=0),
                          positions_m={i: p.copy() for i, p in enumerate(LAYOUT.values())},
                          step="initial", absolute_m={})
    score, _, _ = score_demonstration(
        truth, seen, [key], (Viewer("demonstrator", seen_yaw_rad), ROBOT),
        true_viewers=(Viewer("demonstrator", TRUE_YAW), ROBOT),
        colours={n: "red" for n in LAYOUT}, dt_s=0.0875, margin_m=0.03, band_m=0.01,
        change_m=0.03, required_frames=4, tolerance=3, near_m=near_m)
    return score


def test_the_true_viewpoint_scores_every_relation_right():
    score = _score(TRUE_YAW)
    assert score.true_positives == 1
    assert score.relations_judged > 0
    assert score.relations_correct == score.relations_judged


def test_a_viewpoint_off_by_20_degrees_costs_relation_accuracy():
    score = _score(TRUE_YAW + math.radians(20.0))
    assert score.relations_judged == _score(TRUE_YAW).relations_judged  # judged by the truth
    assert score.relations_correct < score.relations_judged
    # the robot's own point of view is not affected by the demonstrator's
    assert _score(TRUE_YAW - math.radians(20.0)).relations_correct < score.relations_judged


def test_two_objects_of_one_colour_are_told_apart_by_their_tracks():
    """Identity at scoring time comes from positions, not colours: all three are red."""
    score = _score(TRUE_YAW)
    assert score.id_switches == 0 and score.position_errors_m == [0.0, 0.0, 0.0]
