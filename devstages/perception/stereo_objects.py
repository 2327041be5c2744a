"""Objects in one stereo pair: colour regions (segmentation.py) split and matched across the eyes
by disparity channels (disparity.py), each triangulated with the robot's own head kinematics.

This is what the robot sees in one glance; the near-space map stage glances around the table
(saccades), merges the glances and foveates each object to refine it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devstages.perception.disparity import (ChannelSet, DepthPart, DisparityParams,
                                            StereoGeometry, depth_parts, right_counterpart)
from devstages.perception.segmentation import Region, components, palette_masks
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

    @property
    def touches_border(self) -> bool:
        return self.left.touches_border or self.right.touches_border

    @property
    def area_px(self) -> float:
        return 0.5 * (self.left.area_px + self.right.area_px)

    def message(self) -> dict:
        """JSON-able summary for the log."""
        return {"colour": self.colour, "left_centroid_px": self.left.centroid_px.tolist(),
                "right_centroid_px": self.right.centroid_px.tolist(),
                "area_px": self.area_px, "channel": self.part.channel,
                "disparity_px": self.part.disparity_px, "channel_depth_m": self.part.depth_m,
                "point_m": self.point_m.tolist(), "border": self.touches_border}


@dataclass(frozen=True)
class DetectorParams:
    min_area_px: int = 4
    max_chroma_distance: float = 0.08
    max_gap_m: float = 0.03  # two centroid rays further apart than this are not one object
    max_lr_px: float = 3.0  # left-right check: matching back from the right must land this close
    disparity: DisparityParams = DisparityParams()


def detect(images: dict[str, np.ndarray], geometry: StereoGeometry, channels: ChannelSet,
           palette: dict[str, tuple[int, int, int]],
           params: DetectorParams = DetectorParams()) -> list[StereoObject]:
    """Every object of a palette colour seen by both eyes."""
    masks_l = palette_masks(images["left"], palette,
                            max_chroma_distance=params.max_chroma_distance)
    masks_r = palette_masks(images["right"], palette,
                            max_chroma_distance=params.max_chroma_distance)
    out = []
    for colour in palette:
        for region in components(masks_l[colour], colour, min_area_px=params.min_area_px):
            out.extend(_objects_of(region, masks_l[colour], masks_r[colour], geometry, channels,
                                   params))
    return out


def detect_colour(images: dict[str, np.ndarray], geometry: StereoGeometry, channels: ChannelSet,
                  colour: str, palette: dict, params: DetectorParams = DetectorParams(), *,
                  near_left_px=None, radius_px: float = np.inf) -> list[StereoObject]:
    """`detect` for one colour only, and only for left regions within `radius_px` of
    `near_left_px` (cheaper; used while foveating one object)."""
    ml = palette_masks(images["left"], palette, max_chroma_distance=params.max_chroma_distance)
    mr = palette_masks(images["right"], palette, max_chroma_distance=params.max_chroma_distance)
    out = []
    for region in components(ml[colour], colour, min_area_px=params.min_area_px):
        if near_left_px is not None and np.isfinite(radius_px):
            u0, v0, u1, v1 = region.bbox_px
            du = max(u0 - near_left_px[0], 0.0, near_left_px[0] - u1 - 1)
            dv = max(v0 - near_left_px[1], 0.0, near_left_px[1] - v1 - 1)
            if np.hypot(du, dv) > radius_px:
                continue
        out.extend(_objects_of(region, ml[colour], mr[colour], geometry, channels, params))
    return out


def _objects_of(region: Region, mask_l, mask_r, geometry, channels, params) -> list[StereoObject]:
    out = []
    for part in depth_parts(region, mask_l, mask_r, geometry, channels, params.disparity):
        right = right_counterpart(part, mask_r, geometry)
        if right is None or right.area_px < max(2, params.min_area_px // 2):
            continue
        if not _left_right_consistent(part, right, mask_l, mask_r, geometry, channels, params):
            continue
        rp = triangulate(part.region.centroid_px, right.centroid_px, geometry.left_pose,
                         geometry.right_pose, geometry.intr_left, geometry.intr_right)
        if rp.degenerate or not rp.gap_m <= params.max_gap_m:
            continue
        out.append(StereoObject(region.colour, part.region, right, part, rp.point_m, rp.gap_m))
    return out


def _left_right_consistent(part: DepthPart, right: Region, mask_l, mask_r, geometry, channels,
                           params) -> bool:
    """The classic left-right check: the right region's own best disparity, matched back into
    the left image, must land on the left part. A same-coloured object seen by one eye where
    the other eye sees its twin (a false match, a 'ghost' in front of or behind both) fails."""
    back = StereoGeometry(geometry.right_pose, geometry.left_pose, geometry.intr_right,
                          geometry.intr_left)
    parts = depth_parts(right, mask_r, mask_l, back, channels, params.disparity)
    centre_l = part.region.centroid_px
    for rp in parts:
        landed = back.map_left_to_right(rp.region.centroid_px[None], [rp.depth_m])[0, 0]
        if np.linalg.norm(landed - centre_l) <= params.max_lr_px + 0.5 * part.region.diameter_px \
                * (len(parts) > 1):
            return True
    return False
