"""Every palette-coloured blob in an eye image, the demonstrator's skin, and object shape.

`blobs.find_blob` keeps only the largest blob of one colour (a single target); watching a task
needs every object, several of one colour, and the other's hand. Skin has nearly the table's
chromaticity (both are browns), so skin pixels must also be clearly brighter than the
"confuser": whatever else in the scene has skin chromaticity, learned from the first image
(`skin_confuser_brightness`). Shape comes from shading: a box's visible faces are flat (its
brightness is piecewise constant), a sphere's brightness is one smooth quadratic bump, a
cylinder's (flat top, curved side) is neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from devstages.perception.blobs import channel_mean, channel_sum, chroma_distance2, chromaticity
from devstages.perception.segmentation import opened

_EIGHT = np.ones((3, 3), dtype=bool)
SHAPE_NAMES = ("sphere", "box", "cylinder")


@dataclass(frozen=True)
class ColourBlob:
    """One connected component of one palette colour (its mask kept as a crop of its box)."""

    colour: str
    centroid_px: np.ndarray  # (u, v), pixel centres at half-integers
    area_px: int
    bbox_px: tuple[int, int, int, int]  # (u_min, v_min, u_max, v_max), inclusive
    crop: np.ndarray  # bool mask of the box rows v_min..v_max, columns u_min..u_max
    image_shape: tuple[int, int]

    @property
    def touches_border(self) -> bool:
        h, w = self.image_shape
        u0, v0, u1, v1 = self.bbox_px
        return u0 == 0 or v0 == 0 or u1 == w - 1 or v1 == h - 1

    @property
    def mask(self) -> np.ndarray:
        """The full (H, W) mask."""
        out = np.zeros(self.image_shape, dtype=bool)
        u0, v0, u1, v1 = self.bbox_px
        out[v0:v1 + 1, u0:u1 + 1] = self.crop
        return out


def _components(mask: np.ndarray, min_area_px: int, box=None):
    """(crop, row offset, column offset) of each component of at least `min_area_px` pixels,
    holes filled (a highlight inside a blob is part of it), in the order of a whole-image
    labelling. Labelled inside `box` (row and column slices holding every pixel of the mask;
    default its bounding box): its components, numbered in the same raster order, are the
    whole image's, at a fraction of the cost when the mask is small."""
    if box is None:
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size == 0:
            return []
        cols = np.flatnonzero(mask.any(axis=0))
        box = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
    r0, c0 = box[0].start or 0, box[1].start or 0
    labels, n = ndimage.label(mask[box], structure=_EIGHT)
    if n == 0:
        return []
    areas = np.bincount(labels.ravel())
    out = []
    for label, sub in enumerate(ndimage.find_objects(labels), start=1):
        if sub is None or areas[label] < min_area_px:
            continue
        crop = ndimage.binary_fill_holes(labels[sub] == label)
        out.append((crop, sub[0].start + r0, sub[1].start + c0))
    return out


def _blob(colour: str, crop: np.ndarray, v0: int, u0: int, shape) -> ColourBlob:
    rows, cols = np.nonzero(crop)
    return ColourBlob(colour, np.array([cols.mean() + u0 + 0.5, rows.mean() + v0 + 0.5]),
                      int(rows.size), (u0, v0, u0 + crop.shape[1] - 1, v0 + crop.shape[0] - 1),
                      crop, tuple(shape))


def merge_blobs(a: ColourBlob, b: ColourBlob) -> ColourBlob:
    """One blob of the union of two (fragments of one object cut by an arm in front)."""
    u0, v0 = min(a.bbox_px[0], b.bbox_px[0]), min(a.bbox_px[1], b.bbox_px[1])
    u1, v1 = max(a.bbox_px[2], b.bbox_px[2]), max(a.bbox_px[3], b.bbox_px[3])
    crop = np.zeros((v1 - v0 + 1, u1 - u0 + 1), dtype=bool)
    for blob in (a, b):
        bu0, bv0, bu1, bv1 = blob.bbox_px
        crop[bv0 - v0:bv1 - v0 + 1, bu0 - u0:bu1 - u0 + 1] |= blob.crop
    return _blob(a.colour, crop, v0, u0, a.image_shape)


def palette_blobs(image: np.ndarray, palette: dict[str, tuple[int, int, int]], *,
                  max_chroma_distance: float = 0.06, min_brightness: float = 40.0,
                  min_area_px: int = 4, max_area_frac: float = 0.05) -> list[ColourBlob]:
    """All components of every palette colour (chromaticity computed once for all colours).

    Scenery is not an object: a component touching the image border or covering more than
    `max_area_frac` of the image (a pale wall matches "white") is left out."""
    img = np.asarray(image)[..., :3].astype(np.float32)
    names = list(palette)
    targets = chromaticity(np.array([palette[n] for n in names], dtype=np.float32))
    chroma = chromaticity(img)
    r, g = np.ascontiguousarray(chroma[..., 0]), np.ascontiguousarray(chroma[..., 1])
    best = np.full(r.shape, max_chroma_distance ** 2, dtype=np.float32)
    classes = np.full(r.shape, -1, dtype=np.int64)
    for k, (tr, tg) in enumerate(targets):
        d2 = (r - tr) ** 2 + (g - tg) ** 2
        closer = d2 <= best
        best = np.where(closer, d2, best)
        classes[closer] = k
    classes[channel_sum(img) < 3.0 * min_brightness] = -1
    out = []
    # each colour's bounding box, all in one pass (find_objects of the classes numbered from 1)
    boxes = ndimage.find_objects(classes + 1, max_label=len(names))
    for k, box in enumerate(boxes):  # the colours seen, in order, as np.unique gives them
        if box is None:
            continue
        mask = classes == k
        for crop, v0, u0 in _components(mask, min_area_px, box):
            blob = _blob(names[k], crop, v0, u0, mask.shape)
            if not blob.touches_border and blob.area_px <= max_area_frac * mask.size:
                out.append(blob)
    return out


def skin_chroma_mask(image: np.ndarray, skin_rgb, max_chroma_distance: float = 0.045):
    img = np.asarray(image)[..., :3].astype(np.float32)
    target = chromaticity(np.asarray(skin_rgb, dtype=np.float32))
    return chroma_distance2(chromaticity(img), target) <= max_chroma_distance ** 2


def skin_confuser_brightness(image: np.ndarray, skin_rgb) -> float:
    """Median brightness (mean of RGB) of the skin-chromaticity pixels of a scene where the hand
    is a small part: the table (or whatever else shares skin's hue). 0 if nothing does."""
    img = np.asarray(image)[..., :3].astype(np.float32)
    mask = skin_chroma_mask(img, skin_rgb)
    if mask.sum() < 0.05 * mask.size:
        return 0.0
    return float(np.median(img[mask].mean(axis=-1)))


def skin_mask(image: np.ndarray, skin_rgb, confuser_brightness: float, *,
              brightness_ratio: float = 1.12, min_area_px: int = 6) -> np.ndarray:
    """Pixels of skin chromaticity clearly brighter than the confuser; thin lines (the blurred
    edge of a brown table against a pale wall) and small specks removed."""
    img = np.asarray(image)[..., :3].astype(np.float32)
    mask = skin_chroma_mask(img, skin_rgb)
    if confuser_brightness > 0:
        mask &= channel_mean(img) >= brightness_ratio * confuser_brightness
    mask = opened(mask, _EIGHT, 1)
    out = np.zeros(mask.shape, dtype=bool)
    for crop, v0, u0 in _components(mask, min_area_px):
        out[v0:v0 + crop.shape[0], u0:u0 + crop.shape[1]] |= crop
    return out


def hand_point_px(mask: np.ndarray, rest_px: np.ndarray | None, *, tip_band_px: float = 6.0,
                  min_area_px: int = 10) -> np.ndarray | None:
    """The hand in a skin mask: the end of the arm's largest skin component farthest from where
    the hand rests (the forearm trails back towards the body). None when no skin is seen."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    r0, c0 = int(rows[0]), int(cols[0])  # labelled in the mask's box: the same components
    labels, n = ndimage.label(mask[r0:int(rows[-1]) + 1, c0:int(cols[-1]) + 1], structure=_EIGHT)
    if n == 0:
        return None
    areas = np.bincount(labels.ravel())[1:]
    best = int(np.argmax(areas)) + 1
    if areas[best - 1] < min_area_px:
        return None
    rows, cols = np.nonzero(labels == best)
    rows, cols = rows + r0, cols + c0
    pts = np.stack([cols + 0.5, rows + 0.5], axis=1)
    if rest_px is None:
        return pts.mean(axis=0)
    dist = np.linalg.norm(pts - np.asarray(rest_px, float), axis=1)
    tip = pts[dist >= dist.max() - tip_band_px]
    return tip.mean(axis=0)


def touches(mask: np.ndarray, blob: ColourBlob, margin_px: int = 1) -> bool:
    """Whether a full-image mask overlaps the blob or comes within `margin_px` of it."""
    h, w = mask.shape
    u0, v0, u1, v1 = blob.bbox_px
    r0, c0 = max(v0 - margin_px, 0), max(u0 - margin_px, 0)
    window = mask[r0:min(v1 + margin_px, h - 1) + 1, c0:min(u1 + margin_px, w - 1) + 1]
    if not window.any():
        return False
    grown = np.zeros(window.shape, dtype=bool)
    grown[v0 - r0:v0 - r0 + blob.crop.shape[0], u0 - c0:u0 - c0 + blob.crop.shape[1]] = blob.crop
    grown = ndimage.binary_dilation(grown, structure=_EIGHT, iterations=margin_px)
    return bool((grown & window).any())


def mask_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two masks (1 when both are empty: nothing changed)."""
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


# ---- shape from shading --------------------------------------------------------------------
@dataclass(frozen=True)
class ShapeEvidence:
    """Residual variances (grey levels^2, noise removed) of two brightness models of a blob:
    one smooth quadratic (a sphere fits it), three flat levels (a box's faces fit it)."""

    quadratic_var: float
    faceted_var: float
    pixels: int

    def __add__(self, other: "ShapeEvidence") -> "ShapeEvidence":
        n = self.pixels + other.pixels
        if n == 0:
            return self
        return ShapeEvidence((self.quadratic_var * self.pixels +
                              other.quadratic_var * other.pixels) / n,
                             (self.faceted_var * self.pixels + other.faceted_var * other.pixels)
                             / n, n)


NO_EVIDENCE = ShapeEvidence(0.0, 0.0, 0)


def _three_level_var(values: np.ndarray) -> float:
    """Residual variance of 1-D k-means with three levels (Lloyd's, percentile start)."""
    centres = np.percentile(values, [17, 50, 83])
    labels = np.zeros(values.size, dtype=int)
    for _ in range(12):
        labels = np.argmin(np.abs(values[:, None] - centres[None, :]), axis=1)
        centres = np.array([values[labels == k].mean() if np.any(labels == k) else centres[k]
                            for k in range(3)])
    return float(np.var(values - centres[labels]))


def shape_evidence(mean_image: np.ndarray, blob: ColourBlob,
                   noise_var: float = 0.0) -> ShapeEvidence:
    """Evidence from one (time-averaged) image of a blob; `noise_var` is the variance of the
    averaged image's brightness noise, subtracted so that noisy eyes judge like clean ones."""
    inner = ndimage.binary_erosion(blob.crop, structure=_EIGHT)
    rows, cols = np.nonzero(inner)
    if rows.size < 8:
        return NO_EVIDENCE
    u0, v0 = blob.bbox_px[0], blob.bbox_px[1]
    b = np.asarray(mean_image, dtype=np.float64)[..., :3].mean(axis=-1)[rows + v0, cols + u0]
    u = cols - cols.mean()
    v = rows - rows.mean()
    design = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=1).astype(float)
    coef, *_ = np.linalg.lstsq(design, b, rcond=None)
    dof = max(rows.size - design.shape[1], 1)
    quad = float(np.sum((b - design @ coef) ** 2) / dof) - noise_var
    # three free levels fitted to noise keep about 0.19 of its variance (optimal quantiser)
    faceted = _three_level_var(b) - 0.19 * noise_var
    return ShapeEvidence(quad, faceted, int(rows.size))


def classify_shape(evidence: ShapeEvidence, *, cylinder_faceted: float = 9.0,
                   box_margin: float = 6.0) -> str:
    """box when flat faces fit far better than a smooth bump; cylinder when three flat levels
    leave much unexplained (a curved side); sphere otherwise (the smooth bump fits).

    The thresholds (grey levels^2, noise removed) were measured with TinyRenderer's lighting on
    4-6 cm objects seen from 0.5-0.7 m at 128x96, clean and with pixel noise std 8: spheres have
    faceted residuals 1-8 and quadratic ones under 8, cylinders faceted 10-20, boxes faceted
    under 6 with quadratic residuals at least 6 above them.
    """
    if evidence.pixels == 0:
        return "unknown"
    if evidence.faceted_var >= cylinder_faceted:
        return "cylinder"
    if evidence.quadratic_var > evidence.faceted_var + box_margin:
        return "box"
    return "sphere"
