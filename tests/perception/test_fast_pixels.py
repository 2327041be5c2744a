"""The per-pixel arithmetic written out for speed (channel sums, means, chromaticity distances, the
cropped hole fill) gives the numbers numpy's reductions gave, bit for bit, on rendered eye images
with and without pixel noise and after the blurs perception applies."""

from pathlib import Path

import numpy as np
from scipy import ndimage

from devstages.perception.blobs import (channel_mean, channel_sum, chroma_distance2,
                                        chromaticity, colour_mask, largest_blob)
from devstages.sim.scene_config import (COLOURS, DemonstratorConfig, ImageConfig, ObjectConfig,
                                        SceneConfig)
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _images() -> list[np.ndarray]:
    scene = SceneConfig(image=ImageConfig(width_px=128, height_px=96), objects=(
        ObjectConfig(name="red_ball", position_m=(0.32, -0.12, 0.0)),
        ObjectConfig(name="green_block", shape="box", colour="green", position_m=(0.38, 0.02, 0)),
        ObjectConfig(name="blue_cylinder", shape="cylinder", colour="blue", size_m=0.04,
                     height_m=0.06, position_m=(0.34, 0.15, 0.0))),
        demonstrator=DemonstratorConfig())
    out = []
    rng = np.random.default_rng(0)
    with World.open(scene, BALTAZAR, seed=0) as world:
        world.demonstrator.enter()
        for neck in ((-0.1, 0.75), (-0.4, 0.9), (0.2, 0.6)):
            world.set_joints("head", neck)
            for image in world.render_eyes().values():
                out.append(image)
                noisy = image.astype(np.float32) + rng.normal(0.0, 8.0, image.shape)
                out.append(np.clip(np.rint(noisy), 0, 255).astype(np.uint8))
    return out


def _reference_largest_blob(mask):
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return None
    best = int(np.argmax(np.bincount(labels.ravel())[1:])) + 1
    region = ndimage.binary_fill_holes(labels == best)
    rows, cols = np.nonzero(region)
    return (cols.mean() + 0.5, rows.mean() + 0.5, int(region.sum()),
            (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())))


def test_pixel_arithmetic_equals_numpys_reductions_bit_for_bit():
    found = 0
    for image in _images():
        img = image.astype(np.float32)
        for src in (img, ndimage.uniform_filter(img, size=(3, 3, 1)),
                    ndimage.gaussian_filter(img, sigma=(0.7, 0.7, 0))):
            assert np.array_equal(channel_sum(src), src.sum(axis=-1))
            assert np.array_equal(channel_mean(src), src.mean(axis=-1))
            total = src.sum(axis=-1, keepdims=True)
            chroma = src[..., :2] / np.maximum(total, 1.0)
            assert np.array_equal(chromaticity(src), chroma)
            for rgb in COLOURS.values():
                target = chromaticity(np.asarray(rgb, np.float32))
                assert np.array_equal(chroma_distance2(chroma, target),
                                      ((chroma - target) ** 2).sum(axis=-1))
        for name, rgb in COLOURS.items():
            mask = colour_mask(image, rgb)
            target = chromaticity(np.asarray(rgb, np.float32))
            want = ((((chromaticity(img) - target) ** 2).sum(axis=-1) <= 0.08 ** 2)
                    & (img.sum(axis=-1) >= 120.0))
            assert np.array_equal(mask, want), name
            blob, ref = largest_blob(mask, min_area_px=1), _reference_largest_blob(mask)
            assert (blob is None) == (ref is None)
            if blob is not None:
                found += 1
                assert (blob.centroid_px[0], blob.centroid_px[1], blob.area_px,
                        blob.bbox_px) == ref
    assert found >= 12  # the objects, the skin of the hand, the table were seen


def _reference_palette_masks(image, palette, open_px=1):
    """segmentation.palette_masks as first written: the distances stacked, argmin and min over
    them, a whole-image opening per colour."""
    img = ndimage.gaussian_filter(np.asarray(image)[..., :3].astype(np.float32),
                                  sigma=(0.7, 0.7, 0))
    chroma = chromaticity(img)
    names = list(palette)
    dist = np.stack([chroma_distance2(chroma, chromaticity(np.asarray(palette[n], float)))
                     for n in names])
    nearest = np.argmin(dist, axis=0)
    keep = (channel_sum(img) >= 120.0) & (dist.min(axis=0) <= 0.08 ** 2)
    plus = ndimage.generate_binary_structure(2, 1)
    out = {}
    for i, name in enumerate(names):
        mask = keep & (nearest == i)
        if open_px > 0 and mask.any():
            mask = ndimage.binary_opening(mask, structure=plus, iterations=open_px)
        out[name] = mask
    return out


def test_palette_masks_and_the_boxed_opening_equal_the_whole_image_ones():
    from devstages.perception.segmentation import opened, palette_masks
    seen = 0
    for image in _images():
        for open_px in (1, 2):
            got = palette_masks(image, COLOURS, open_px=open_px)
            want = _reference_palette_masks(image, COLOURS, open_px=open_px)
            assert list(got) == list(want)
            for name in want:
                assert np.array_equal(got[name], want[name]), name
                seen += int(want[name].any())
    assert seen >= 12
    rng = np.random.default_rng(3)
    for structure in (np.ones((3, 3), dtype=bool), ndimage.generate_binary_structure(2, 1)):
        for k in range(300):  # masks touching the border, empty ones, speckle, small blocks
            h, w = rng.integers(1, 40, 2)
            mask = rng.random((h, w)) < rng.uniform(0.0, 0.9)
            if k % 3 == 0:
                mask[:] = False
                r, c = rng.integers(0, h), rng.integers(0, w)
                mask[r:r + rng.integers(1, 8), c:c + rng.integers(1, 8)] = True
            for iterations in (1, 2):
                assert np.array_equal(opened(mask, structure, iterations), ndimage.binary_opening(
                    mask, structure=structure, iterations=iterations))
