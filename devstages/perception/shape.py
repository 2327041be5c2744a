"""Shape class of a foveated object from its silhouette and shading (sphere, box, cylinder).

Cues a small image still carries (the object is 10-20 px across at the fovea):
- a sphere's silhouette is a disc from every viewpoint: round (moment ellipse axis ratio near 1)
  and as full as its ellipse (solidity near 1), with shading that varies smoothly everywhere;
- a box is seen from above-front as flat faces, each of nearly uniform brightness, meeting at
  straight edges: its brightness clusters into a few levels with sharp steps between them;
- a cylinder is a flat-shaded top ellipse over a side whose brightness varies across it:
  elongated in the image when upright (moment ellipse axis ratio well below 1).
The classifier is a two-question rule on these features; "unknown" when the region is too small
to tell. It is measured (shape accuracy) but not gated: D5.2 names colours, not shapes.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

SHAPES = ("sphere", "box", "cylinder")


def silhouette_features(mask: np.ndarray) -> dict[str, float]:
    rows, cols = np.nonzero(mask)
    n = len(rows)
    if n < 3:
        return {"axis_ratio": 1.0, "fill": 1.0, "aspect": 1.0}
    y, x = rows - rows.mean(), cols - cols.mean()
    cov = np.cov(np.stack([x, y])) + np.eye(2) / 12.0  # pixel area
    evals = np.sort(np.linalg.eigvalsh(cov))
    axis_ratio = float(np.sqrt(evals[0] / evals[1]))
    ellipse_area = np.pi * 4.0 * np.sqrt(evals[0] * evals[1])
    fill = float(n / ellipse_area)
    height = rows.max() - rows.min() + 1
    width = cols.max() - cols.min() + 1
    return {"axis_ratio": axis_ratio, "fill": fill, "aspect": float(height / width)}


def shading_features(mask: np.ndarray, image: np.ndarray) -> dict[str, float]:
    """How much of the region is flat-shaded: fraction of interior pixels whose brightness
    differs little from their neighbours' (a face), against the smooth gradient of a sphere."""
    grey = np.asarray(image, float)[..., :3].mean(axis=-1)
    grey = ndimage.uniform_filter(grey, size=2)  # pixel noise
    interior = ndimage.binary_erosion(mask, iterations=1)
    if interior.sum() < 4:
        return {"flat": 0.5, "spread": 0.0}
    gy, gx = np.gradient(grey)
    grad = np.hypot(gx, gy)[interior]
    values = grey[interior]
    spread = float(np.percentile(values, 90) - np.percentile(values, 10))
    flat = float(np.mean(grad < max(2.0, 0.08 * spread)))
    return {"flat": flat, "spread": spread}


def classify_shape(mask: np.ndarray, image: np.ndarray, *, min_area_px: int = 20
                   ) -> tuple[str, dict[str, float]]:
    """("sphere" | "box" | "cylinder" | "unknown", features).

    The thresholds were read off the features of foveated objects in random scenes of the
    pathway's pool (128x96 images, several seeds); shape accuracy is measured, not gated.
    """
    feats = {**silhouette_features(mask), **shading_features(mask, image)}
    if int(mask.sum()) < min_area_px:
        return "unknown", feats
    if feats["axis_ratio"] < 0.7:
        return "cylinder", feats  # an upright cylinder: elongated (tilted by perspective off
        # the image centre, so the moment ellipse and not the bounding box says so)
    if feats["flat"] < 0.13:
        return "sphere", feats  # shading varies everywhere: no flat face
    return "box", feats
