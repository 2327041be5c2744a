"""Colour regions of one eye image: the 'different objects have different colours' half of D5.2's
near-space segmentation (section 4.2, Figure 8 left).

Pixels are labelled by chromaticity against a palette (the (r, g) chromaticity of `blobs.py`, so
shading does not change the label), cleaned by a morphological opening (pixel noise makes isolated false pixels),
and split into 8-connected components. Disparity (`disparity.py`) then splits a component whose
parts lie at different depths; this module knows nothing of depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from devstages.perception.blobs import channel_sum, chroma_distance2, chromaticity


EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class Region:
    """A set of pixels of one colour in one image."""

    colour: str
    mask: np.ndarray  # (H, W) bool

    @property
    def area_px(self) -> int:
        return int(self.mask.sum())

    @property
    def centroid_px(self) -> np.ndarray:
        rows, cols = np.nonzero(self.mask)
        return np.array([cols.mean() + 0.5, rows.mean() + 0.5])

    @property
    def bbox_px(self) -> tuple[int, int, int, int]:
        rows, cols = np.nonzero(self.mask)
        return int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())

    @property
    def touches_border(self) -> bool:
        h, w = self.mask.shape
        u0, v0, u1, v1 = self.bbox_px
        return u0 == 0 or v0 == 0 or u1 == w - 1 or v1 == h - 1

    @property
    def diameter_px(self) -> float:
        """Equivalent diameter sqrt(4 A / pi): the apparent size, robust to the blob's outline."""
        return float(np.sqrt(4.0 * self.area_px / np.pi))

    def mean_rgb(self, image: np.ndarray) -> tuple[float, float, float]:
        return tuple(float(v) for v in np.asarray(image)[self.mask].reshape(-1, 3).mean(axis=0))


def palette_masks(image: np.ndarray, palette: dict[str, tuple[int, int, int]], *,
                  max_chroma_distance: float = 0.08, min_brightness: float = 40.0,
                  open_px: int = 1, smooth_px: float = 0.7) -> dict[str, np.ndarray]:
    """{colour: (H, W) bool} for every palette colour, each pixel given to at most one colour
    (the nearest in chromaticity), isolated noise pixels removed by an opening of `open_px`."""
    img = np.asarray(image)[..., :3].astype(np.float32)
    if smooth_px > 0:  # pixel noise: chromaticity of a small neighbourhood, not of one pixel
        img = ndimage.gaussian_filter(img, sigma=(smooth_px, smooth_px, 0))
    chroma = chromaticity(img)
    names = list(palette)
    # the nearest colour and its distance, as np.argmin and np.min over the stacked distances
    # give them (the first of equal distances), without the stack
    nearest = np.zeros(chroma.shape[:-1], dtype=np.intp)
    best = None
    for i, n in enumerate(names):
        d = chroma_distance2(chroma, chromaticity(np.asarray(palette[n], float)))
        if best is None:
            best = d
        else:
            nearer = d < best
            nearest[nearer] = i
            best = np.where(nearer, d, best)
    bright = channel_sum(img) >= 3.0 * min_brightness
    close = best <= max_chroma_distance ** 2
    plus = ndimage.generate_binary_structure(2, 1)
    out = {}
    for i, name in enumerate(names):
        mask = bright & close & (nearest == i)
        if open_px > 0 and mask.any():
            # a plus-shaped opening removes isolated noise pixels, keeps 2-px-wide parts
            mask = opened(mask, plus, open_px)
        out[name] = mask
    return out


def opened(mask: np.ndarray, structure: np.ndarray, iterations: int) -> np.ndarray:
    """`ndimage.binary_opening(mask, structure, iterations)`, computed over the mask's bounding
    box grown by what the opening can reach (the same pixels: an opening stays inside its
    mask's erosion grown back, and outside the box the mask is empty, as the image's border is
    to the opening), at a fraction of the cost of a whole image when the mask is small."""
    reach = iterations * (max(structure.shape) // 2) + 1
    any_rows, any_cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if any_rows.size == 0:
        return ndimage.binary_opening(mask, structure=structure, iterations=iterations)
    r0, r1 = max(int(any_rows[0]) - reach, 0), int(any_rows[-1]) + reach + 1
    c0, c1 = max(int(any_cols[0]) - reach, 0), int(any_cols[-1]) + reach + 1
    out = np.zeros_like(mask, dtype=bool)
    out[r0:r1, c0:c1] = ndimage.binary_opening(mask[r0:r1, c0:c1], structure=structure,
                                               iterations=iterations)
    return out


def components(mask: np.ndarray, colour: str, *, min_area_px: int = 4) -> list[Region]:
    """8-connected components of a mask with at least `min_area_px` pixels (holes filled: a
    specular highlight is part of the object)."""
    labels, n = ndimage.label(mask, structure=EIGHT)
    if n == 0:
        return []
    areas = np.bincount(labels.ravel())[1:]
    out = []
    for i in np.nonzero(areas >= min_area_px)[0]:
        out.append(Region(colour, ndimage.binary_fill_holes(labels == i + 1)))
    return out


def bridged_components(mask: np.ndarray, occluders: np.ndarray, colour: str, *,
                       min_area_px: int = 4) -> list[Region]:
    """Components of `mask`, where pieces separated only by other objects' pixels (an occluder
    cutting a partly hidden object in two) are one region: the pieces are grouped by the
    connected component of mask | occluders they fall in."""
    pieces = components(mask, colour, min_area_px=1)
    if len(pieces) < 2:
        return [p for p in pieces if p.area_px >= min_area_px]
    joined, _ = ndimage.label(mask | occluders, structure=EIGHT)
    groups: dict[int, np.ndarray] = {}
    for piece in pieces:
        key = int(np.bincount(joined[piece.mask]).argmax())
        groups[key] = groups[key] | piece.mask if key in groups else piece.mask
    return [Region(colour, m) for m in groups.values() if m.sum() >= min_area_px]


def regions(image: np.ndarray, palette: dict[str, tuple[int, int, int]], *,
            min_area_px: int = 4, **kwargs) -> list[Region]:
    """Every colour component of every palette colour in the image."""
    out = []
    for name, mask in palette_masks(image, palette, **kwargs).items():
        out.extend(components(mask, name, min_area_px=min_area_px))
    return out
