"""Identities kept by the tracker the observer watches with, on synthetic stereo points (no
simulator): the demonstrator's arm cutting an object's blob in two must not start a second
track for it (one of two same-coloured objects, scored as the stage scores identity); a track
hidden for long keeps a valid covariance and takes its object back; an object just put down
does not take a same-coloured blob a hand away; and an object lifted while partly covered is
followed, not left on the table."""

import numpy as np

from devstages.imitation.observer import ObserverParams, TaskObserver, _TrackNotes
from devstages.imitation.scoring import identity_map
from devstages.perception.camera import Intrinsics
from devstages.perception.multi_tracker import HandTracker, StereoView, TrackerParams
from devstages.perception.scene_blobs import ColourBlob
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


def test_an_object_just_put_down_does_not_take_a_blob_a_hand_away():
    """Carried out of sight, a track comes back with a hand's velocity uncertainty; seen at
    rest it must again have a tight gate, and, seen in the last frame, it is not lost: a
    same-coloured blob 10 cm away (another object's, or one merged with the arm) is not it."""
    tracker, hand = _observer_tracker()
    start, placed = np.array([0.40, 0.10, 0.66]), np.array([0.557, -0.163, 0.658])
    for k in range(40):
        if k < 5:
            at, seen = start, True  # at rest before the pick
        elif k < 25:  # carried to `placed`, hidden in the hand from frame 8
            at = start + (placed - start) * (k - 4) / 20 + np.array([0.0, 0.0, 0.05])
            seen = k < 8
        else:
            at, seen = placed, True  # put down
        hand.step(at + np.array([0.0, 0.0, 0.05]))
        tracker.step([("blue", at)] if seen else [], hand)
    (track,) = tracker.tracks
    assert track.state == "static"
    hand.step(np.array([0.418, -0.085, 0.72]))  # the hand goes to another object
    tracker.step([("blue", np.array([0.470, -0.116, 0.671]))], hand)  # 10 cm from `placed`
    assert np.linalg.norm(track.position_m - placed) < 0.02


def _blob(area_px: int) -> ColourBlob:
    side = int(np.ceil(np.sqrt(area_px)))
    crop = np.zeros((side, side), dtype=bool)
    crop.flat[:area_px] = True
    return ColourBlob("blue", np.array([60.0, 40.0]), area_px, (55, 35, 54 + side, 34 + side),
                      crop, (96, 128))


def test_a_shrunk_blob_of_a_still_object_is_used_once_it_is_too_far_for_a_partial_view():
    """A still object partly covered is seen but not used (its point is biased); lifted in the
    hand, still partly covered, its point is a hand's lift away: then it is used, or the track
    stays on the table while its object is carried off (and a second track is born for it)."""
    params = ObserverParams(dt_s=DT, tracker=TrackerParams(dt_s=DT))
    observer = TaskObserver(params, {"blue": COLOURS["blue"]}, COLOURS["skin"],
                            {"left": EYE, "right": EYE}, shirt_rgb=COLOURS["shirt"],
                            table_rgb=COLOURS["table"])
    at = np.array([0.55, 0.25, 0.655])
    observer.tracker.step([("blue", at)])
    (track,) = observer.tracker.tracks
    observer.notes[track.id] = _TrackNotes(ref_area={"left": 40.0, "right": 40.0})
    view = StereoView(np.array([0.0, 0.035, 1.0]), np.array([0.0, -0.035, 1.0]))
    skins = {e: np.zeros((96, 128), dtype=bool) for e in ("left", "right")}
    pair = {"left": _blob(22), "right": _blob(20)}  # shrunk by half: partly covered
    points = [at + np.array([0.0, 0.0, 0.01]), at + np.array([0.0, 0.0, 0.08]),
              at + np.array([-0.12, -0.04, 0.09])]
    weigh = observer._weigher([pair] * 3, skins, points, view)
    assert weigh(track, 0) == float("inf")  # 1 cm off: a partial view, not used
    assert np.isfinite(weigh(track, 1))  # 8 cm up: lifted, used
    assert weigh(track, 2) == float("inf")  # 16 cm off: not where a still object can have gone
