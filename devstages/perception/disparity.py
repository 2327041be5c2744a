"""Disparity channels: depth segmentation by comparing the two eye images at several disparities
(D5.2 section 4.1: "segment objects at different depths, by computing the disparity between
images using different disparity channels").

Each channel is one disparity hypothesis. The eyes verge and tilt, so their images are not
rectified and a disparity is not one horizontal shift everywhere; the robot's own head
kinematics turn each channel into a depth plane (fronto-parallel to the left camera, spaced
uniformly in inverse depth, i.e. uniformly in disparity) and that plane into a pixel mapping
left -> right. Comparing the left colour mask with the right one mapped through channel k says,
per pixel, how well "this pixel is at disparity k" explains both images.

Objects of uniform colour have no texture inside: the evidence is at their outlines (the
aperture problem), so costs are summed over windows, and a region's pixels far from any outline
take the channel of the nearest pixel that has evidence. A colour region whose outline pixels
fall into two channel clusters far apart is two objects at different depths (one partly
behind the other) and is split.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from devstages.perception.camera import Intrinsics
from devstages.perception.segmentation import EIGHT, Region


@dataclass(frozen=True)
class ChannelSet:
    """Depth planes (left-camera z, m) of the channels, near to far."""

    depths_m: np.ndarray

    @classmethod
    def uniform_in_disparity(cls, near_m: float, far_m: float, step_px: float,
                             intr: Intrinsics, baseline_m: float) -> "ChannelSet":
        """Channels `step_px` of disparity apart between the near and far depths."""
        d_near = intr.fx_px * baseline_m / near_m
        d_far = intr.fx_px * baseline_m / far_m
        n = max(2, int(np.ceil((d_near - d_far) / step_px)) + 1)
        disparities = np.linspace(d_near, d_far, n)
        return cls(intr.fx_px * baseline_m / disparities)

    def __len__(self) -> int:
        return len(self.depths_m)

    def depth_at(self, channel: float) -> float:
        """Depth of a fractional channel index (interpolated in inverse depth)."""
        inv = np.interp(channel, np.arange(len(self)), 1.0 / self.depths_m)
        return float(1.0 / inv)


@dataclass(frozen=True)
class StereoGeometry:
    """What the mapping needs: both eye poses (world <- camera) and intrinsics (robot's model)."""

    left_pose: np.ndarray
    right_pose: np.ndarray
    intr_left: Intrinsics
    intr_right: Intrinsics
    # learned: where the right eye really sees a point, against where the model says it does
    # (perception.stereo_alignment); the model's cameras sit slightly askew on a real head
    right_offset_px: tuple[float, float] = (0.0, 0.0)

    def map_left_to_right(self, uv_left: np.ndarray, depths_m) -> np.ndarray:
        """(K, N, 2) right-image pixels of left pixels (N, 2) placed at each depth (K,)."""
        il, ir = self.intr_left, self.intr_right
        uv = np.asarray(uv_left, float).reshape(-1, 2)
        rays = np.stack([(uv[:, 0] - il.cx_px) / il.fx_px, (uv[:, 1] - il.cy_px) / il.fy_px,
                         np.ones(len(uv))], axis=1)
        right_from_left = np.linalg.inv(self.right_pose) @ self.left_pose
        rot, trans = right_from_left[:3, :3], right_from_left[:3, 3]
        rr = rays @ rot.T  # (N, 3)
        z = np.asarray(depths_m, float).reshape(-1, 1, 1)
        pc = z * rr[None] + trans[None, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = ir.fx_px * pc[..., 0] / pc[..., 2] + ir.cx_px + self.right_offset_px[0]
            v = ir.fy_px * pc[..., 1] / pc[..., 2] + ir.cy_px + self.right_offset_px[1]
        return np.stack([u, v], axis=-1)


@dataclass(frozen=True)
class DepthPart:
    """A colour region at one depth: its left-image pixels and its (fractional) channel."""

    region: Region
    channel: float
    depth_m: float
    disparity_px: float  # horizontal left-right offset of its centroid at that channel
    evidence: float  # cost contrast between the best and the worst channel (0 = no evidence)
    costs: np.ndarray | None = None  # (K,) the part's mean cost per channel

    def candidate_channels(self, tolerance: float = 0.03) -> list[float]:
        """Channels of the local minima of the cost within `tolerance` of the best: a repeated
        pattern (two same-coloured objects side by side) matches at more than one disparity."""
        if self.costs is None:
            return [self.channel]
        c = self.costs
        best = float(c.min())
        out = [self.channel]
        for k in range(len(c)):
            left = c[k - 1] if k > 0 else np.inf
            right = c[k + 1] if k < len(c) - 1 else np.inf
            if c[k] <= left and c[k] <= right and c[k] <= best + tolerance \
                    and abs(k - self.channel) >= 2:
                out.append(float(k))
        return out

    def at_channel(self, channel: float, channels: "ChannelSet",
                   geometry: "StereoGeometry") -> "DepthPart":
        depth = channels.depth_at(channel)
        centre = self.region.centroid_px
        right = geometry.map_left_to_right(centre[None], [depth])[0, 0]
        return DepthPart(self.region, channel, depth, float(centre[0] - right[0]),
                         self.evidence, self.costs)


@dataclass(frozen=True)
class DisparityParams:
    window_px: int = 5  # side of the window costs are summed over
    margin_px: int = 4  # crop around a region: outlines need some background
    min_contrast: float = 0.25  # cost range over channels that counts as evidence
    min_split_gap_channels: float = 2.0  # channel distance between two depths to split
    min_part_px: int = 6  # each part of a split at least this many pixels
    min_part_fraction: float = 0.15  # ... and this fraction of the region's evidence pixels


def _sample(mask: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Nearest-pixel sample of a mask at pixel coordinates (centres at +0.5); 0 outside.
    (Bilinear sampling cost 2x more and changed no decision: centroids, not channels, give the
    sub-pixel position.)"""
    h, w = mask.shape
    u, v = uv[..., 0], uv[..., 1]
    ok = np.isfinite(u) & np.isfinite(v)
    ui = np.where(ok, np.floor(np.where(ok, u, -1.0)), -1).astype(np.int64)
    vi = np.where(ok, np.floor(np.where(ok, v, -1.0)), -1).astype(np.int64)
    inside = (ui >= 0) & (ui < w) & (vi >= 0) & (vi < h)
    out = np.zeros(uv.shape[:-1], dtype=np.float32)
    out[inside] = mask[vi[inside], ui[inside]]
    return out


def _crop(region: Region, margin: int) -> tuple[slice, slice]:
    h, w = region.mask.shape
    u0, v0, u1, v1 = region.bbox_px
    return slice(max(0, v0 - margin), min(h, v1 + margin + 1)), \
        slice(max(0, u0 - margin), min(w, u1 + margin + 1))


def channel_costs(region: Region, mask_left: np.ndarray, mask_right: np.ndarray,
                  geometry: StereoGeometry, channels: ChannelSet,
                  params: DisparityParams = DisparityParams()):
    """Windowed per-pixel cost (K, h, w) over a crop around the region, the crop's slices, and
    the crop's pixel centres (h, w, 2). Cost = mean |left mask - right mask mapped| in the window."""
    rows, cols = _crop(region, params.margin_px + params.window_px // 2)
    vv, uu = np.mgrid[rows, cols]
    uv = np.stack([uu + 0.5, vv + 0.5], axis=-1).astype(float)
    right_uv = geometry.map_left_to_right(uv.reshape(-1, 2), channels.depths_m)
    warped = _sample(mask_right, right_uv).reshape(len(channels),
                                                                      *uv.shape[:2])
    diff = np.abs(mask_left[rows, cols].astype(np.float32)[None] - warped)
    cost = ndimage.uniform_filter(diff, size=(1, params.window_px, params.window_px),
                                  mode="nearest")
    return cost, (rows, cols), uv


def _subchannel(costs: np.ndarray) -> float:
    """Parabola through the minimum and its neighbours (fractional channel index)."""
    k = int(np.argmin(costs))
    if 0 < k < len(costs) - 1:
        a, b, c = costs[k - 1], costs[k], costs[k + 1]
        denom = a - 2 * b + c
        if denom > 1e-9:
            return float(k + 0.5 * (a - c) / denom)
    return float(k)


def _part(region_mask: np.ndarray, colour: str, costs: np.ndarray, channel: float,
          channels: ChannelSet, geometry: StereoGeometry) -> DepthPart:
    part = DepthPart(Region(colour, region_mask), channel, 0.0, 0.0,
                     float(costs.max() - costs.min()), costs)
    return part.at_channel(channel, channels, geometry)


def depth_parts(region: Region, mask_left: np.ndarray, mask_right: np.ndarray,
                geometry: StereoGeometry, channels: ChannelSet,
                params: DisparityParams = DisparityParams(),
                occluders: np.ndarray | None = None) -> list[DepthPart]:
    """The region's depth (one part) or, when its outline pixels sit at two depths far apart,
    its two parts at their depths (each part's pixels are those its channel explains better).

    Outline pixels next to `occluders` (other objects' pixels) are no evidence for a split: an
    occluding edge moves with the occluder's disparity, not with this region's."""
    cost, crop, uv = channel_costs(region, mask_left, mask_right, geometry, channels, params)
    local = region.mask[crop]
    near_region = ndimage.binary_dilation(local, structure=EIGHT, iterations=2)
    region_cost = cost[:, near_region].mean(axis=1)
    best = _subchannel(region_cost)
    contrast = cost.max(axis=0) - cost.min(axis=0)
    pixel_best = np.argmin(cost, axis=0)
    evident = local & (contrast >= params.min_contrast)
    if occluders is not None:
        evident &= ~ndimage.binary_dilation(occluders[crop], structure=EIGHT,
                                            iterations=params.window_px // 2 + 1)
    single = [_part(region.mask, region.colour, region_cost, best, channels, geometry)]
    if evident.sum() < 2 * params.min_part_px:
        return single
    values = pixel_best[evident].astype(float)
    # two-means in channel units, started at the extremes
    lo, hi = values.min(), values.max()
    if hi - lo < params.min_split_gap_channels:
        return single
    for _ in range(10):
        assign = np.abs(values - lo) > np.abs(values - hi)
        if assign.all() or (~assign).all():
            return single
        lo, hi = values[~assign].mean(), values[assign].mean()
    n_lo, n_hi = int((~assign).sum()), int(assign.sum())
    min_n = max(params.min_part_px, params.min_part_fraction * len(values))
    if hi - lo < params.min_split_gap_channels or min(n_lo, n_hi) < min_n:
        return single
    k_lo, k_hi = int(round(lo)), int(round(hi))
    smooth = ndimage.uniform_filter(cost[[k_lo, k_hi]], size=(1, 3, 3), mode="nearest")
    prefer_hi = smooth[1] < smooth[0]
    decided = evident & (np.abs(smooth[1] - smooth[0]) > 0.05)
    if not decided.any():
        return single
    # pixels without evidence take the label of the nearest pixel that has it
    _, (ri, ci) = ndimage.distance_transform_edt(~decided, return_indices=True)
    label_hi = prefer_hi[ri, ci] & local
    label_lo = local & ~label_hi
    parts = []
    for part_local, k in ((label_lo, lo), (label_hi, hi)):
        if part_local.sum() < params.min_part_px:
            return single
        full = np.zeros_like(region.mask)
        full[crop] = part_local
        sub = cost[:, part_local].mean(axis=1)
        k_fine = _subchannel(sub)
        if abs(k_fine - k) > params.min_split_gap_channels:
            k_fine = float(k)
        parts.append(_part(full, region.colour, sub, k_fine, channels, geometry))
    return parts


def footprint(part: DepthPart, shape: tuple[int, int], geometry: StereoGeometry) -> np.ndarray:
    """Right-image pixels where the part's left pixels land through its channel (closed)."""
    rows, cols = np.nonzero(part.region.mask)
    uv = np.stack([cols + 0.5, rows + 0.5], axis=1).astype(float)
    right = geometry.map_left_to_right(uv, [part.depth_m])[0]
    h, w = shape
    ok = np.all(np.isfinite(right), axis=1)
    ur = np.floor(right[ok, 0]).astype(int)
    vr = np.floor(right[ok, 1]).astype(int)
    inside = (ur >= 0) & (ur < w) & (vr >= 0) & (vr < h)
    out = np.zeros((h, w), dtype=bool)
    out[vr[inside], ur[inside]] = True
    return ndimage.binary_closing(out, structure=EIGHT) | out if out.any() else out


def right_counterpart(part: DepthPart, mask_right: np.ndarray, geometry: StereoGeometry,
                      *, slack_px: int = 2, exclude: np.ndarray | None = None) -> Region | None:
    """The right-image pixels of the same object: the right colour mask where the part's pixels
    land through its channel (grown by `slack_px`: the channel is a plane, the object is not),
    without the `exclude` pixels (what a nearer part of the same region covers)."""
    foot = footprint(part, mask_right.shape, geometry)
    if not foot.any():
        return None
    foot = ndimage.binary_dilation(foot, structure=EIGHT, iterations=slack_px)
    mask = mask_right & foot
    if exclude is not None:
        mask &= ~exclude
    if mask.sum() < 2:
        return None
    return Region(part.region.colour, mask)  # all its pieces: an occluder may cut it
