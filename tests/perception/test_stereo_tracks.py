"""StereoTracks' learnt correction hook: a track filters the corrected stereo point, and without a
correction the head model's point as it is (what every other user of StereoTracks gets)."""

import numpy as np

from devstages.perception.stereo import RayPoint
from devstages.perception.stereo_tracks import ColourModel, StereoTracks

RED = (200.0, 30.0, 30.0)
HEAD_POINT_M = np.array([0.35, -0.10, 0.66])


class _FixedHead:
    """A head model whose triangulation of any blob pair is one fixed point."""

    def triangulate(self, uv_left, uv_right, q_neck, q_eyes) -> RayPoint:
        return RayPoint(HEAD_POINT_M.copy(), 0.0, 0.5, False)


def _images() -> dict[str, np.ndarray]:
    img = np.full((48, 64, 3), 90, dtype=np.uint8)
    img[20:26, 30:36] = RED
    return {"left": img, "right": img.copy()}


def _track_after(correct_m, steps: int = 3) -> np.ndarray:
    tracks = StereoTracks(_FixedHead(), 0.05, {"red": ColourModel(RED)}, correct_m=correct_m)
    for _ in range(steps):
        tracks.update(_images(), np.zeros(2), np.zeros(3))
    track = tracks.tracks["red"]
    assert track.seen
    return track.position_m, track.measured_m


def test_a_track_holds_the_corrected_point():
    shift = np.array([-0.03, 0.01, 0.04])
    position, measured = _track_after(lambda p: p + shift)
    np.testing.assert_allclose(measured, HEAD_POINT_M + shift, atol=1e-12)
    np.testing.assert_allclose(position, HEAD_POINT_M + shift, atol=1e-6)


def test_without_a_correction_the_head_models_point_is_kept():
    position, measured = _track_after(None)
    np.testing.assert_allclose(measured, HEAD_POINT_M, atol=1e-12)
    np.testing.assert_allclose(position, HEAD_POINT_M, atol=1e-6)
