import numpy as np

from devstages.perception.blobs import colour_mask, find_blob

RED = (220, 30, 30)


def _disc_image(w=64, h=48, centre=(20.3, 30.7), radius=5.0, colour=RED, shade=1.0):
    img = np.full((h, w, 3), (140, 105, 75), dtype=np.uint8)
    v, u = np.mgrid[0:h, 0:w] + 0.5
    inside = (u - centre[0]) ** 2 + (v - centre[1]) ** 2 <= radius ** 2
    img[inside] = (np.array(colour) * shade).astype(np.uint8)
    return img, inside


def test_centroid_of_a_disc_is_subpixel_accurate():
    img, inside = _disc_image()
    blob = find_blob(img, RED)
    assert blob is not None
    assert np.linalg.norm(blob.centroid_px - np.array([20.3, 30.7])) < 0.15
    assert blob.area_px == inside.sum()
    assert not blob.touches_border


def test_shading_keeps_the_match_and_highlights_are_filled():
    img, inside = _disc_image(shade=0.5)
    img[29:32, 19:22] = 255  # a specular highlight inside the blob
    blob = find_blob(img, RED)
    assert blob is not None and blob.area_px == inside.sum()


def test_other_colours_and_darkness_do_not_match():
    img, _ = _disc_image(colour=(255, 0, 255))
    assert find_blob(img, RED) is None
    dark = np.zeros((10, 10, 3), np.uint8)
    dark[..., 0] = 20
    assert not colour_mask(dark, RED).any()


def test_largest_component_wins_and_border_is_flagged():
    img, _ = _disc_image(centre=(2.0, 24.0), radius=6.0)
    img[5:7, 50:52] = RED
    blob = find_blob(img, RED)
    assert blob.touches_border and blob.centroid_px[0] < 6
