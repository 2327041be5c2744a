"""The multi-object tracker on synthetic 3-D measurements (no simulator): identities survive
occlusion, a carried object hidden in the hand follows the hand, motion states are right."""

import math

import numpy as np

from devstages.perception.multi_tracker import (BEING_MOVED, MOVING, STATIC, HandTracker,
                                                MultiObjectTracker, StereoView, TrackerParams)

DT = 0.0875


def _tracker():
    p = TrackerParams(dt_s=DT)
    return MultiObjectTracker(p), HandTracker(p)


def _ids(tracker, positions):
    """Which track id sits nearest each true position."""
    return [min(tracker.tracks, key=lambda t: np.linalg.norm(t.position_m - p)).id
            for p in positions]


def test_a_hidden_object_keeps_its_track_id_while_a_same_coloured_one_stays_in_view():
    tracker, hand = _tracker()
    a, b = np.array([0.50, 0.00, 0.65]), np.array([0.50, 0.12, 0.65])
    hand_path = [np.array([0.60, -0.10 + 0.02 * k, 0.75]) for k in range(30)]
    for k in range(30):
        hand.step(hand_path[k])
        hidden = 6 <= k < 20  # the hand passes in front of A for 14 frames
        meas = [("red", b + np.random.default_rng(k).normal(0, 0.002, 3))]
        if not hidden:
            meas.append(("red", a + np.random.default_rng(100 + k).normal(0, 0.002, 3)))
        tracker.step(meas, hand)
        if k == 0:
            first = _ids(tracker, [a, b])
        if hidden:
            track_a = tracker.by_id()[first[0]]
            assert not track_a.matched and track_a.state == STATIC
            assert np.linalg.norm(track_a.position_m - a) < 0.01  # held, not drifting
    assert len(tracker.tracks) == 2
    assert _ids(tracker, [a, b]) == first
    assert all(t.matched for t in tracker.tracks)


def test_an_object_carried_out_of_sight_follows_the_hand_and_is_taken_back_by_its_track():
    tracker, hand = _tracker()
    start, other = np.array([0.45, 0.0, 0.65]), np.array([0.45, 0.30, 0.65])
    v = np.array([0.0, 0.25, 0.0])  # m/s, the hand carries A towards B
    positions, states = [], []
    for k in range(40):
        moving = k >= 10
        offset = v * DT * (k - 10) if moving else np.zeros(3)
        obj = start + offset + (np.array([0, 0, 0.05]) if moving else 0)
        hand.step(obj + [0.0, 0.0, 0.04] if moving else np.array([0.62, 0.1, 0.72]))
        hidden = 22 <= k < 28  # A is hidden in the hand for six frames
        meas = [("red", other)]
        if not hidden:
            meas.append(("red", obj))
        tracker.step(meas, hand)
        if k == 0:
            first = _ids(tracker, [start, other])
        positions.append(obj)
        states.append(tracker.by_id()[first[0]].state)
        if k == 27:  # predicted with the hand's velocity while hidden
            assert np.linalg.norm(tracker.by_id()[first[0]].position_m - obj) < 0.03
    assert states[5] == STATIC and states[20] == BEING_MOVED
    assert len(tracker.tracks) == 2
    assert _ids(tracker, [positions[-1], other]) == first


def test_an_object_moving_away_from_the_hand_is_moving_not_being_moved():
    tracker, hand = _tracker()
    for k in range(12):
        hand.step(np.array([0.65, 0.12, 0.72]))  # resting, far away
        tracker.step([("blue", np.array([0.45, -0.1 + 0.03 * k, 0.65]))], hand)
    assert tracker.tracks[0].state == MOVING
    assert np.linalg.norm(tracker.tracks[0].velocity_m_s - [0, 0.03 / DT, 0]) < 0.05


def test_a_spurious_blob_seen_once_starts_no_track():
    tracker, hand = _tracker()
    for k in range(10):
        meas = [("green", np.array([0.5, 0.0, 0.65]))]
        if k == 4:
            meas.append(("yellow", np.array([0.4, 0.2, 0.65])))
        tracker.step(meas, hand)
    assert [t.colour for t in tracker.tracks] == ["green"]


def test_a_biased_partial_view_neither_moves_a_still_object_nor_flies_its_track_away():
    """pathway_realistic seed 0: an arm in front of a block shrank its blob, the stereo centroid
    jumped 6 cm, and the track coasted off the table on the velocity it read (a new track was
    born: an identity switch). A partial view the caller marks as unusable is seen, not used."""
    tracker, hand = _tracker()
    block = np.array([0.66, 0.20, 0.60])
    partial = {3, 4}  # frames whose blob shrank: measured 3 and 6 cm off

    def weigh(track, i):
        return np.inf if k in partial else 1.0

    for k in range(12):
        hand.step(np.array([0.5, 0.1 + 0.02 * k, 0.7]))
        seen = 5 <= k < 9  # then covered for four frames
        point = block + ([0.03 * (k - 2), 0.0, 0.0] if k in partial else 0.0)
        meas = [] if seen else [("green", point)]
        tracker.step(meas, hand, weigh=weigh)
        track = tracker.tracks[0]
        assert track.state == STATIC, k
        assert np.linalg.norm(track.position_m - block) < 0.01, k
    assert len(tracker.tracks) == 1


def test_a_moving_track_unseen_slows_and_comes_to_rest_instead_of_coasting_off():
    tracker, hand = _tracker()
    for k in range(6):  # slides away from the hand, then is covered for good
        hand.step(np.array([0.65, 0.12, 0.72]))
        tracker.step([("blue", np.array([0.45, -0.1 + 0.03 * k, 0.65]))], hand)
    assert tracker.tracks[0].state == MOVING
    last = tracker.tracks[0].position_m.copy()
    for k in range(30):
        hand.step(np.array([0.65, 0.12, 0.72]))
        tracker.step([], hand)
    track = tracker.tracks[0]
    assert track.state == STATIC
    assert np.linalg.norm(track.velocity_m_s) < 1e-9
    # (1 + 1/2 + 1/4) x 3 cm and then at rest, not 30 frames x 3 cm on
    assert np.linalg.norm(track.position_m - last) < 0.06


# the robot's eyes as observe_task holds them (centres 7 cm apart, 0.25 m above the table top)
EYES = StereoView(np.array([0.05, 0.035, 0.90]), np.array([0.05, -0.035, 0.90]))


def _stereo_jitter(point, rng, along_std_m=0.009, across_std_m=0.001):
    """A triangulated point: centimetre depth noise along its line of sight, millimetres across
    (what 128x96 eyes measured under pixel noise 8, pathway_realistic seed 3)."""
    sight = (point - EYES.centre_m) / np.linalg.norm(point - EYES.centre_m)
    noise = rng.normal(0.0, across_std_m, 3)
    noise -= (noise @ sight) * sight
    return point + noise + rng.normal(0.0, along_std_m) * sight


def _static_frames(view, path, seed=3):
    tracker, hand = _tracker()
    rng = np.random.default_rng(seed)
    states = []
    for point in path:
        hand.step(np.array([0.65, 0.12, 0.72]))  # at rest, away
        tracker.step([("red", _stereo_jitter(point, rng))], hand, view=view)
        states.append(tracker.tracks[0].state)
    assert len(tracker.tracks) == 1
    return np.array([s == STATIC for s in states])


def test_stereo_depth_jitter_does_not_make_a_still_object_move():
    """pathway_realistic seed 3 missed 3 of 20 key frames: a still ball's stereo depth
    jittered ~1 cm, its 3-frame spread passed the 1.2 cm static radius one frame in ten, and
    "all objects static" never held the three frames a task point needs. Judged across the
    line of sight (depth discounted by the stereo ratio), it is still in every frame."""
    still = [np.array([0.50, 0.10, 0.65])] * 120
    assert _static_frames(EYES, still).all()
    assert _static_frames(None, still).mean() < 0.95  # in plain metres: the failure


def test_an_object_carried_across_the_line_of_sight_is_not_still():
    """The discount is along the line of sight only: an object lifted and carried at 15 cm/s
    (the demonstrator's hand is faster) is never judged static while it moves."""
    path = [np.array([0.50, 0.10 - 0.013 * k, 0.65 + 0.004 * k]) for k in range(20)]
    static = _static_frames(EYES, path)
    assert not static[3:].any()


def _carry(start, end, frames: int, lift_m: float = 0.1):
    """Object positions of a pick-and-place: lifted, carried, set down (min-jerk in between)."""
    out = []
    for k in range(frames):
        s = k / (frames - 1)
        s = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
        out.append(start + s * (end - start) + [0.0, 0.0, lift_m * math.sin(math.pi * s)])
    return out


def test_two_same_coloured_objects_swapping_places_behind_the_hand_keep_their_tracks():
    """B is carried out of the way, A is carried over the place B left (hidden in the hand for
    part of the way) and set down there, then B is set down where A was: the two objects of one
    colour have traded places, and each track must follow its own object, not the places."""
    tracker, hand = _tracker()
    a, b, aside = (np.array([0.45, 0.00, 0.62]), np.array([0.47, 0.14, 0.62]),
                   np.array([0.56, 0.26, 0.62]))
    rest = np.array([0.62, 0.0, 0.72])
    rng = np.random.default_rng(0)
    where = {"A": a.copy(), "B": b.copy()}
    script = [("B", _carry(b, aside, 14)), ("A", _carry(a, b, 14)), ("B", _carry(aside, a, 16))]
    frames = [(None, None)] * 5
    for name, path in script:
        frames += [(name, p) for p in path] + [(None, None)] * 5
    first = None
    for k, (moving, point) in enumerate(frames):
        if moving is not None:
            where[moving] = point
        hand.step(where[moving] + [0.0, 0.0, 0.04] if moving else rest)
        meas = []
        for name, p in where.items():
            hidden = moving == name and 5 <= k % 19 < 9  # in the hand for a few frames
            if not hidden:
                meas.append(("red", p + rng.normal(0, 0.002, 3)))
        tracker.step(meas, hand)
        if first is None:
            first = dict(zip(("A", "B"), _ids(tracker, [a, b])))
    assert len(tracker.tracks) == 2
    assert dict(zip(("A", "B"), _ids(tracker, [where["A"], where["B"]]))) == first
    assert np.linalg.norm(where["A"] - b) < 1e-9 and np.linalg.norm(where["B"] - a) < 1e-9
