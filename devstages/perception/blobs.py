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


def chromaticity(rgb) -> np.ndarray:
    """(..., 2) normalised (r, g) of (..., 3) RGB values."""
    rgb = np.asarray(rgb, dtype=np.float32)
    total = rgb.sum(axis=-1, keepdims=True)
    return rgb[..., :2] / np.maximum(total, 1.0)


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
    chroma = chromaticity(img)
    dist2 = ((chroma - target) ** 2).sum(axis=-1)
    bright = img.sum(axis=-1) >= 3.0 * min_brightness
    return (dist2 <= max_chroma_distance ** 2) & bright


def largest_blob(mask: np.ndarray, *, min_area_px: int = 2) -> Blob | None:
    """The largest 8-connected component of `mask` (holes filled), or None if too small."""
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return None
    areas = np.bincount(labels.ravel())[1:]
    best = int(np.argmax(areas)) + 1
    region = ndimage.binary_fill_holes(labels == best)
    area = int(region.sum())
    if area < min_area_px:
        return None
    rows, cols = np.nonzero(region)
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
