"""Identities kept by the tracker the observer watches with, on synthetic stereo points (no
simulator): the demonstrator's arm cutting an object's blob in two must not start a second
track for it (one of two same-coloured objects, scored as the stage scores identity), and a
track hidden for long keeps a valid covariance and takes its object back."""

import numpy as np

from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.imitation.scoring import identity_map
from devstages.perception.camera import Intrinsics
from devstages.perception.multi_tracker import HandTracker, TrackerParams
from devstages.palette import COLOURS

DT = 0.0875
EYE = Intrinsics.from_vertical_fov(128, 96, 60.0)


def _observer_tracker():
    """The multi-object tracker exactly as the observer builds it."""
    params = ObserverParams(dt_s=DT, tracker=TrackerParams(dt_s=DT))
    observer = TaskObserver(params, {"blue": COLOURS["blue"]}, COLOURS["skin"],
                            {"left": EYE, "right": EYE}, shirt_rgb=COLOURS["shirt"],
                            table_rgb=COLOURS["table"])
    return observer.tracker, HandTracker(params.tracker)


def _switches(history, truth, colours):
    """CLEAR-MOT identity switches, as the stage counts them."""
    last, switches = {}, 0
    for tracks in history:
        for track_id, name in identity_map(tracks, truth, colours).items():
            switches += int(name in last and last[name] != track_id)
            last[name] = track_id
    return switches


def test_an_arm_cutting_a_blob_in_two_does_not_give_its_object_a_second_identity():
    tracker, hand = _observer_tracker()
    rng = np.random.default_rng(3)
    a, b = np.array([0.54, 0.125, 0.662]), np.array([0.48, 0.245, 0.662])  # both blue
    upper, lower = np.array([-0.006, -0.005, 0.022]), np.array([-0.015, -0.005, -0.021])
    history = []
    for k in range(40):
        hand.step(np.array([0.47, 0.25, 0.72]) + rng.normal(0, 0.003, 3))
        if 10 <= k < 17:  # the arm lies across A: its blob is two parts, each paired in stereo
            seen_a = [a + upper, a + lower]
        elif 17 <= k < 20:  # only the lower part shows
            seen_a = [a + lower]
        else:
            seen_a = [a]
        meas = [("blue", p + rng.normal(0, 0.001, 3)) for p in seen_a + [b]]
        tracker.step(meas, hand)
        history.append({t.id: (t.position_m, t.matched, t.state, t.colour)
                        for t in tracker.tracks})
    assert len(tracker.tracks) == 2
    assert _switches(history, {"a": a, "b": b}, {"a": "blue", "b": "blue"}) == 0


def test_a_track_hidden_for_long_keeps_a_covariance_and_takes_its_object_back():
    tracker, hand = _observer_tracker()
    a = np.array([0.50, 0.00, 0.66])
    for k in range(80):
        hand.step(np.array([0.50, 0.0, 0.72]))
        hidden = 5 <= k < 70  # the hand rests on A for 65 frames
        tracker.step([] if hidden else [("blue", a)], hand)
        track = tracker.tracks[0]
        assert np.linalg.eigvalsh(track.kf.P).min() > -1e-9
        assert np.isfinite(track.position_sigma_m())
    assert len(tracker.tracks) == 1 and tracker.tracks[0].matched
    assert np.linalg.norm(tracker.tracks[0].position_m - a) < 0.01
