"""Objects in one stereo pair: colour regions (segmentation.py) split and matched across the eyes
by disparity channels (disparity.py), each triangulated with the robot's own head kinematics.

This is what the robot sees in one glance; the near-space map stage glances around the table
(saccades), merges the glances and foveates each object to refine it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scipy import ndimage

from devstages.perception.disparity import (ChannelSet, DepthPart, DisparityParams,
                                            StereoGeometry, depth_parts, footprint,
                                            right_counterpart)
from devstages.perception.segmentation import EIGHT, Region, bridged_components, palette_masks
from devstages.perception.stereo import triangulate


@dataclass(frozen=True)
class StereoObject:
    """One object as seen in one stereo pair."""

    colour: str
    left: Region
    right: Region
    part: DepthPart
    point_m: np.ndarray  # triangulated from the two centroids (robot's model)
    triangulation_gap_m: float
    right_centroid_px: np.ndarray  # measured; for a part split off by disparity, where its
    # left centroid lands through its channel (the two eyes see different pieces of a partly
    # hidden object, so its measured right centroid is not the same point)

    @property
    def touches_border(self) -> bool:
        return self.left.touches_border or self.right.touches_border

    @property
    def area_px(self) -> float:
        return 0.5 * (self.left.area_px + self.right.area_px)

    def message(self) -> dict:
        """JSON-able summary for the log."""
        return {"colour": self.colour, "left_centroid_px": self.left.centroid_px.tolist(),
                "right_centroid_px": self.right_centroid_px.tolist(),
                "area_px": self.area_px, "channel": self.part.channel,
                "disparity_px": self.part.disparity_px, "channel_depth_m": self.part.depth_m,
                "point_m": self.point_m.tolist(), "border": self.touches_border}


@dataclass(frozen=True)
class DetectorParams:
    min_area_px: int = 4
    max_chroma_distance: float = 0.08
    max_gap_m: float = 0.03  # two centroid rays further apart than this are not one object
    disparity: DisparityParams = DisparityParams()


def eye_masks(images: dict[str, np.ndarray], palette: dict[str, tuple[int, int, int]],
              params: DetectorParams = DetectorParams()) -> dict[str, dict[str, np.ndarray]]:
    """{eye: {colour: mask}} of a stereo pair, as `detect` segments it."""
    return {eye: palette_masks(images[eye], palette,
                               max_chroma_distance=params.max_chroma_distance)
            for eye in ("left", "right")}


def detect(images: dict[str, np.ndarray], geometry: StereoGeometry, channels: ChannelSet,
           palette: dict[str, tuple[int, int, int]],
           params: DetectorParams = DetectorParams(), *, masks=None) -> list[StereoObject]:
    """Every object of a palette colour seen by both eyes (`masks`: the pair's `eye_masks`,
    when the caller has them already)."""
    masks = masks if masks is not None else eye_masks(images, palette, params)
    masks_l, masks_r = masks["left"], masks["right"]
    out = []
    for colour in palette:
        others = np.any([m for c, m in masks_l.items() if c != colour], axis=0)
        regions = bridged_components(masks_l[colour], others, colour,
                                     min_area_px=params.min_area_px)
        out.extend(_objects_of_colour(regions, masks_l[colour], masks_r[colour], geometry,
                                      channels, params, others))
    return out


def detect_colour(images: dict[str, np.ndarray], geometry: StereoGeometry, channels: ChannelSet,
                  colour: str, palette: dict, params: DetectorParams = DetectorParams(), *,
                  near_left_px=None, radius_px: float = np.inf) -> list[StereoObject]:
    """`detect` for one colour only, and only for left regions within `radius_px` of
    `near_left_px` (cheaper; used while foveating one object)."""
    masks = eye_masks(images, palette, params)
    ml, mr = masks["left"], masks["right"]
    regions = []
    others = np.any([m for c, m in ml.items() if c != colour], axis=0)
    for region in bridged_components(ml[colour], others, colour, min_area_px=params.min_area_px):
        if near_left_px is not None and np.isfinite(radius_px):
            u0, v0, u1, v1 = region.bbox_px
            du = max(u0 - near_left_px[0], 0.0, near_left_px[0] - u1 - 1)
            dv = max(v0 - near_left_px[1], 0.0, near_left_px[1] - v1 - 1)
            if np.hypot(du, dv) > radius_px:
                continue
        regions.append(region)
    return _objects_of_colour(regions, ml[colour], mr[colour], geometry, channels, params,
                              others)


def _objects_of_colour(regions: list[Region], mask_l, mask_r, geometry, channels, params,
                       occluders=None) -> list[StereoObject]:
    """Parts of all left regions of one colour, matched to right pixels under the uniqueness
    constraint: a right pixel belongs to one left region. Unambiguous parts (one good disparity)
    claim their right pixels first; a part that also fits at another disparity (a same-coloured
    twin side by side makes a 'ghost' match) takes the disparity whose right pixels are free."""
    parts, owner = [], []
    for r, region in enumerate(regions):
        for part in depth_parts(region, mask_l, mask_r, geometry, channels, params.disparity,
                                occluders):
            parts.append(part)
            owner.append(r)
    nearer = []  # right pixels of the nearer parts of the same region (they occlude)
    for i, part in enumerate(parts):
        ex = np.zeros(mask_r.shape, dtype=bool)
        for j, other in enumerate(parts):
            if j != i and owner[j] == owner[i] and other.depth_m < part.depth_m:
                ex |= ndimage.binary_dilation(footprint(other, mask_r.shape, geometry),
                                              structure=EIGHT)
        nearer.append(ex)
    options = []
    for i, part in enumerate(parts):
        split = sum(o == owner[i] for o in owner) > 1
        cands = []
        for k in part.candidate_channels():
            at = part.at_channel(k, channels, geometry)
            right = right_counterpart(at, mask_r, geometry, slack_px=1 if split else 2,
                                      exclude=nearer[i])
            if right is not None and right.area_px >= max(2, params.min_area_px // 2):
                cands.append((float(part.costs[int(round(k))]) if part.costs is not None
                              else 0.0, at, right))
        options.append(sorted(cands, key=lambda c: c[0]))
    claimed = np.zeros(mask_r.shape, dtype=np.int32)  # 1 + index of the claiming region
    out = []
    for i in sorted(range(len(parts)), key=lambda i: (len(options[i]), -parts[i].region.area_px)):
        for _, at, right in options[i]:
            others = (claimed > 0) & (claimed != owner[i] + 1)  # the parts of one region
            if (right.mask & others).sum() > 0.5 * right.area_px:   # (split by disparity) share
                continue
            split = sum(o == owner[i] for o in owner) > 1
            uv_right = geometry.map_left_to_right(at.region.centroid_px[None],
                                                  [at.depth_m])[0, 0] if split \
                else right.centroid_px
            rp = triangulate(at.region.centroid_px, uv_right, geometry.left_pose,
                             geometry.right_pose, geometry.intr_left, geometry.intr_right)
            if rp.degenerate or not rp.gap_m <= params.max_gap_m:
                break  # the part's own best match is inconsistent: no second-best guess
            claimed[right.mask & (claimed == 0)] = owner[i] + 1
            out.append(StereoObject(at.region.colour, at.region, right, at, rp.point_m,
                                    rp.gap_m, uv_right))
            break
    return out
