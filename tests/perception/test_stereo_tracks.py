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


def test_a_blob_picked_in_the_masks_box_is_the_one_of_the_whole_image():
    """_pick_blob labels only the box the mask occupies: the blob labelling the whole image
    picks, for `largest` and `lowest` alike (random masks, blobs at the border, ties)."""
    from scipy import ndimage

    from devstages.perception.stereo_tracks import _pick_blob

    def whole_image(mask, min_area_px, pick):
        labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
        if n == 0:
            return None
        areas = np.bincount(labels.ravel())[1:]
        boxes = ndimage.find_objects(labels)
        best = int(np.argmax(areas)) + 1
        if pick == "lowest":
            big = [i for i in range(n) if areas[i] >= 0.25 * areas[best - 1]]
            best = max(big, key=lambda i: boxes[i][0].stop) + 1
        region = ndimage.binary_fill_holes(labels == best)
        if int(region.sum()) < min_area_px:
            return None
        rows, cols = np.nonzero(region)
        return (cols.mean() + 0.5, rows.mean() + 0.5, int(region.sum()),
                (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())))

    rng = np.random.default_rng(1)
    found = 0
    for k in range(400):
        mask = np.zeros((48, 64), dtype=bool)
        for _ in range(rng.integers(0, 5)):
            r, c = rng.integers(-3, 48), rng.integers(-3, 64)
            mask[max(r, 0):r + rng.integers(1, 12), max(c, 0):c + rng.integers(1, 12)] = True
        if k % 4 == 0:
            mask |= rng.random(mask.shape) < 0.02
        for pick in ("largest", "lowest"):
            got, want = _pick_blob(mask, 2, pick), whole_image(mask, 2, pick)
            assert (got is None) == (want is None)
            if got is not None:
                found += 1
                assert (got.centroid_px[0], got.centroid_px[1], got.area_px, got.bbox_px) == want
    assert found > 400
