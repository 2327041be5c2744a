"""Spatial relations from two points of view (seed 4.3), without the simulator."""

import numpy as np

from devstages.imitation.relations import (ROBOT, Viewer, across_the_table, describe,
                                           ordering_slots, orderings_equal, slot_agreement)

DEMO = across_the_table()


def _texts(positions, viewer):
    return {r.text() for r in describe(positions, viewer, 0.03)}


def test_left_and_right_swap_across_the_table_and_a_swap_move_is_seen_from_both_sides():
    before = {"A": np.array([0.5, 0.10]), "B": np.array([0.5, -0.05])}  # A on the robot's left
    after = {"A": np.array([0.5, -0.15]), "B": np.array([0.5, -0.05])}
    assert {"A left of B", "B right of A"} <= _texts(before, ROBOT)
    assert {"A right of B", "B left of A"} <= _texts(before, DEMO)
    assert {"B left of A", "A right of B"} <= _texts(after, ROBOT)
    assert {"A left of B", "B right of A"} <= _texts(after, DEMO)
    assert not orderings_equal(before, after, ROBOT, 0.03)


def test_the_demonstrators_left_is_in_front_of_the_robot_when_it_sits_at_the_robots_right():
    side = Viewer("demonstrator", np.pi / 2)  # at the robot's right, facing +y (its left)
    positions = {"blue": np.array([0.35, 0.0]), "red": np.array([0.60, 0.0])}
    assert "blue left of red" in _texts(positions, side)
    assert "blue in front of red" in _texts(positions, ROBOT)  # nearer to the robot


def test_between_and_level():
    positions = {"A": np.array([0.5, 0.0]), "B": np.array([0.5, 0.15]),
                 "C": np.array([0.52, -0.15])}
    robot = _texts(positions, ROBOT)
    assert "A between B and C" in robot  # named from the viewer's left to right
    assert "A between C and B" in _texts(positions, DEMO)
    assert not any("front" in t or "behind" in t for t in robot if "A" in t and "C" in t)


def test_a_move_that_changes_only_distances_keeps_every_ordering():
    before = {"A": np.array([0.45, 0.2]), "B": np.array([0.5, 0.0]), "C": np.array([0.55, -0.1])}
    after = dict(before, A=np.array([0.42, 0.3]))  # further out on the same side
    assert orderings_equal(before, after, ROBOT, 0.03)
    assert orderings_equal(before, after, DEMO, 0.03)


def test_scoring_skips_true_separations_at_the_margin():
    truth = {"A": np.array([0.5, 0.0]), "B": np.array([0.5, 0.031])}  # 3.1 cm, margin 3 cm
    seen = {"A": np.array([0.5, 0.0]), "B": np.array([0.5, 0.029])}
    slots = ordering_slots(truth, ROBOT, 0.03, band_m=0.01)
    assert slots[("lateral", "A", "B")] is None
    correct, judged = slot_agreement(ordering_slots(seen, ROBOT, 0.03), slots)
    assert judged == 1 and correct == 1  # only the depth slot (level) is judged


def test_the_planners_own_view_answers_as_ordering_slots_does():
    """placement's plain-float slots for the robot's own viewpoint (asked for every candidate
    layout) give the same answers as ordering_slots from the ROBOT viewer."""
    from devstages.imitation.slots import _robot_slots
    from devstages.imitation.relations import ROBOT, ordering_slots

    rng = np.random.default_rng(0)
    for _ in range(500):
        layout = {n: rng.uniform([0.25, -0.3], [0.34, -0.02]) for n in ("a", "b", "c")}
        for band_m in (0.0, 0.012):
            assert _robot_slots(layout, 0.03, band_m) == ordering_slots(layout, ROBOT, 0.03,
                                                                        band_m)
