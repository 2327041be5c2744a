"""Colour blobs from RGB pixels: the only way the robot finds targets and its own hand.

Segmentation works in chromaticity (r, g) = (R, G) / (R + G + B), so shading changes brightness
but not the match; specular highlights inside a blob are filled back in so they do not pull the
centroid. Centroids use the pixel-centre convention of `camera.py` (top-left centre (0.5, 0.5)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class Blob:
    centroid_px: np.ndarray  # (u, v) = (column, row), pixel centres at half-integers
    area_px: int
    bbox_px: tuple[int, int, int, int]  # (u_min, v_min, u_max, v_max), inclusive pixel indices
    touches_border: bool  # a cut blob's centroid is biased towards the image centre


def channel_sum(rgb: np.ndarray) -> np.ndarray:
    """`rgb.sum(axis=-1)` of (..., 3) float32 values, added in the order numpy's reduction adds
    them, (r + g) + b, so equal bit for bit; a tenth of its cost on an eye image (a reduction
    over a 3-long axis pays its set-up per pixel)."""
    return (rgb[..., 0] + rgb[..., 1]) + rgb[..., 2]


def channel_mean(rgb: np.ndarray) -> np.ndarray:
    """`rgb.mean(axis=-1)` of an (..., 3) float32 image, bit for bit: the sum divided as np.mean
    divides it (by an intp count, in float64, cast back)."""
    total = channel_sum(rgb)
    return np.true_divide(total, np.intp(3), out=total, casting="unsafe")


def chroma_distance2(chroma: np.ndarray, target) -> np.ndarray:
    """`((chroma - target) ** 2).sum(axis=-1)` for (..., 2) chromaticities, bit for bit. Each
    channel is taken apart first: numpy pays its loop set-up per pixel on a broadcast over a
    2-long last axis (a tenth of the cost on an eye image)."""
    target = np.asarray(target)
    if target.shape != (2,):
        d = chroma - target
        return d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    d0 = chroma[..., 0] - target[0]
    d1 = chroma[..., 1] - target[1]
    d0 *= d0
    d1 *= d1
    d0 += d1
    return d0


def chromaticity(rgb) -> np.ndarray:
    """(..., 2) normalised (r, g) of (..., 3) RGB values (each channel divided on its own,
    the numbers of the broadcast division at a fraction of its cost on an image)."""
    rgb = np.asarray(rgb, dtype=np.float32)
    total = np.maximum(channel_sum(rgb), 1.0)
    if rgb.ndim < 2:
        return rgb[..., :2] / np.asarray(total)[..., None]
    out = np.empty(rgb.shape[:-1] + (2,), dtype=np.result_type(rgb, total))
    np.divide(rgb[..., 0], total, out=out[..., 0])
    np.divide(rgb[..., 1], total, out=out[..., 1])
    return out


def colour_mask(image: np.ndarray, colour_rgb, *, max_chroma_distance: float = 0.08,
                min_brightness: float = 40.0) -> np.ndarray:
    """Boolean (H, W) mask of pixels whose chromaticity is near `colour_rgb`'s.

    Dark pixels (sum of channels / 3 under `min_brightness`) are excluded: their chromaticity is
    noise.
    """
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {img.shape}")
    img = img[..., :3].astype(np.float32)
    target = chromaticity(np.asarray(colour_rgb, dtype=np.float32))
    dist2 = chroma_distance2(chromaticity(img), target)
    bright = channel_sum(img) >= 3.0 * min_brightness
    return (dist2 <= max_chroma_distance ** 2) & bright


def largest_blob(mask: np.ndarray, *, min_area_px: int = 2) -> Blob | None:
    """The largest 8-connected component of `mask` (holes filled), or None if too small. Holes
    are filled inside the component's bounding box only: a hole is enclosed by the component,
    so it lies inside the box, and background touching the box's edge reaches the image's
    (the same region as a whole-image fill, at a fraction of its cost)."""
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return None
    areas = np.bincount(labels.ravel())[1:]
    best = int(np.argmax(areas)) + 1
    rows_sl, cols_sl = ndimage.find_objects(labels, max_label=best)[best - 1]
    crop = ndimage.binary_fill_holes(labels[rows_sl, cols_sl] == best)
    area = int(crop.sum())
    if area < min_area_px:
        return None
    rows, cols = np.nonzero(crop)
    rows, cols = rows + rows_sl.start, cols + cols_sl.start
    centroid = np.array([cols.mean() + 0.5, rows.mean() + 0.5])
    h, w = mask.shape
    bbox = (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max()))
    border = bbox[0] == 0 or bbox[1] == 0 or bbox[2] == w - 1 or bbox[3] == h - 1
    return Blob(centroid, area, bbox, bool(border))


def find_blob(image: np.ndarray, colour_rgb, *, max_chroma_distance: float = 0.08,
              min_brightness: float = 40.0, min_area_px: int = 2) -> Blob | None:
    """Segment `colour_rgb` in `image` and return its largest blob (None when not seen)."""
    mask = colour_mask(image, colour_rgb, max_chroma_distance=max_chroma_distance,
                       min_brightness=min_brightness)
    return largest_blob(mask, min_area_px=min_area_px)


def find_in_eyes(images: dict[str, np.ndarray], colour_rgb, **kwargs) -> dict[str, Blob | None]:
    """`find_blob` in each eye image: {"left": Blob | None, "right": ...}."""
    return {eye: find_blob(img, colour_rgb, **kwargs) for eye, img in images.items()}
