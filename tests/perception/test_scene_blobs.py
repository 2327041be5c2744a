"""Blobs of every palette colour, skin against a same-hued table, shape from shading (no
simulator: synthetic images)."""

import numpy as np

from devstages.perception.scene_blobs import (ShapeEvidence, classify_shape, hand_point_px,
                                              palette_blobs, shape_evidence,
                                              skin_confuser_brightness, skin_mask, touches)

TABLE, SKIN, RED = (131, 98, 70), (225, 175, 140), (220, 30, 30)


def _image(h=48, w=64, fill=TABLE):
    img = np.zeros((h, w, 3), np.uint8)
    img[:] = fill
    return img


def test_every_component_of_every_colour_but_not_scenery():
    img = _image()
    img[5:10, 5:10] = RED
    img[20:26, 30:35] = RED  # a second red object
    img[0:48, 60:64] = (235, 235, 235)  # a pale wall at the border
    blobs = palette_blobs(img, {"red": RED, "white": (235, 235, 235)})
    assert sorted(b.area_px for b in blobs) == [25, 30]
    assert all(b.colour == "red" for b in blobs)
    assert np.allclose(sorted(b.centroid_px[0] for b in blobs), [7.5, 32.5])


def test_skin_is_told_from_a_table_of_the_same_hue_by_brightness():
    img = _image()
    img[20:30, 10:30] = SKIN  # a forearm reaching left, the hand at its left end
    confuser = skin_confuser_brightness(img, SKIN)
    assert abs(confuser - np.mean(TABLE)) < 1
    mask = skin_mask(img, SKIN, confuser)
    assert mask.sum() == 200 and not mask[:20].any()
    assert skin_mask(img, SKIN, 0.0).sum() > 1000  # chromaticity alone takes the table too
    tip = hand_point_px(mask, rest_px=np.array([40.0, 25.0]))
    assert tip[0] < 16  # the end farthest from where the hand rests


def test_skin_touching_an_object_is_seen():
    img = _image()
    img[10:20, 10:20] = RED
    blob = palette_blobs(img, {"red": RED})[0]
    skin = np.zeros(img.shape[:2], bool)
    skin[10:20, 22:30] = True  # two pixels away
    assert touches(skin, blob, 3) and not touches(skin, blob, 1)


def _shaded(kind, rng, noise):
    """Evidence from the mean of three noisy frames of a 14x14 blob shaded like a sphere, a box
    or a cylinder, in a 128x96 image."""
    v, u = np.mgrid[0:14, 0:14].astype(float)
    if kind == "sphere":
        grey = 150 - 0.12 * ((u - 4) ** 2 + (v - 4) ** 2)  # a 20-level bump, as rendered
    elif kind == "box":
        grey = np.where(v < 5, 190.0, np.where(u < 7, 150.0, 120.0))
    else:  # flat top, side shaded across
        grey = np.where(v < 4, 180.0, 110 + 6 * np.abs(u - 6.5))
    mask_image = _image(96, 128)
    mask_image[10:24, 20:34] = RED
    blob = palette_blobs(mask_image, {"red": RED})[0]
    frames = []
    for _ in range(3):
        img = np.zeros((96, 128, 3))
        img[10:24, 20:34] = (grey + rng.normal(0, noise, grey.shape))[..., None]
        frames.append(img)
    noise_var = noise ** 2 / 3  # the grey of the mean of three frames
    return shape_evidence(np.mean(frames, axis=0), blob, noise_var)


def test_shape_from_shading():
    """The rule's logic on clean shading of the rendered sizes (under pixel noise its accuracy
    is measured in the simulator: observe_task's shape_accuracy)."""
    rng = np.random.default_rng(0)
    for noise in (0.0,):
        for kind in ("sphere", "box", "cylinder"):
            evidence = ShapeEvidence(0.0, 0.0, 0)
            for _ in range(4):  # four task points' worth of evidence
                evidence = evidence + _shaded(kind, rng, noise)
            assert classify_shape(evidence) == kind, (kind, noise, evidence)


def _whole_image_components(mask, min_area_px):
    """scene_blobs._components as first written: the whole image labelled."""
    from scipy import ndimage

    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    areas = np.bincount(labels.ravel())
    out = []
    for label, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is not None and areas[label] >= min_area_px:
            out.append((ndimage.binary_fill_holes(labels[box] == label), box[0].start,
                        box[1].start))
    return out


def test_components_labelled_in_the_masks_box_are_the_whole_images():
    """Blobs, skin and the hand are found labelling only the box the mask occupies: the same
    components in the same order as labelling the whole image (random scenes of blocks)."""
    from scipy import ndimage

    from devstages.perception import scene_blobs

    rng = np.random.default_rng(0)
    palette = {"red": RED, "green": (30, 200, 30), "blue": (30, 30, 220), "skin": SKIN}
    found = blobs = 0
    for _ in range(150):
        img = _image(96, 128)
        for _ in range(rng.integers(0, 9)):
            colour = list(palette.values())[rng.integers(len(palette))]
            r, c = rng.integers(-4, 96), rng.integers(-4, 128)
            h, w = rng.integers(1, 20, 2)
            img[max(r, 0):r + h, max(c, 0):c + w] = colour
        img = np.clip(img + rng.normal(0, 4, img.shape), 0, 255).astype(np.uint8)
        mask = skin_mask(img, SKIN, 0.0) if rng.random() < 0.5 else \
            ndimage.binary_opening(scene_blobs.skin_chroma_mask(img, SKIN))
        got, want = scene_blobs._components(mask, 4), _whole_image_components(mask, 4)
        assert len(got) == len(want)
        for (a, ra, ca), (b, rb, cb) in zip(got, want):
            assert (ra, ca) == (rb, cb) and np.array_equal(a, b)
        found += len(want)
        tip = hand_point_px(mask, np.array([60.0, 80.0]))
        labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
        if n:
            areas = np.bincount(labels.ravel())[1:]
            rows, cols = np.nonzero(labels == int(np.argmax(areas)) + 1)
            if rows.size >= 10:
                pts = np.stack([cols + 0.5, rows + 0.5], axis=1)
                dist = np.linalg.norm(pts - np.array([60.0, 80.0]), axis=1)
                assert tip.tobytes() == pts[dist >= dist.max() - 6.0].mean(axis=0).tobytes()
        got = [(b.colour, b.bbox_px, b.area_px, b.centroid_px.tobytes())
               for b in palette_blobs(img, palette)]
        assert got == _whole_image_palette_blobs(img, palette)
        blobs += len(got)
    assert found > 100 and blobs > 100


def _whole_image_palette_blobs(img, palette):
    """palette_blobs as first written (np.unique over the classes, whole-image labelling)."""
    from devstages.perception.blobs import channel_sum, chromaticity
    from devstages.perception.scene_blobs import _blob

    img = img.astype(np.float32)
    names = list(palette)
    targets = chromaticity(np.array([palette[n] for n in names], dtype=np.float32))
    chroma = chromaticity(img)
    r, g = chroma[..., 0], chroma[..., 1]
    best = np.full(r.shape, 0.06 ** 2, dtype=np.float32)
    classes = np.full(r.shape, -1, dtype=np.int64)
    for k, (tr, tg) in enumerate(targets):
        d2 = (r - tr) ** 2 + (g - tg) ** 2
        closer = d2 <= best
        best = np.where(closer, d2, best)
        classes[closer] = k
    classes[channel_sum(img) < 120.0] = -1
    out = []
    for k in np.unique(classes):
        if k >= 0:
            mask = classes == k
            for crop, v0, u0 in _whole_image_components(mask, 4):
                b = _blob(names[k], crop, v0, u0, mask.shape)
                if not b.touches_border and b.area_px <= 0.05 * mask.size:
                    out.append((b.colour, b.bbox_px, b.area_px, b.centroid_px.tobytes()))
    return out
