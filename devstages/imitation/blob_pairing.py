"""Which blob is which object when colours repeat (plain numpy, scipy): fragments of one object
cut by the demonstrator's arm, same-coloured blobs paired across the eyes, and a still object
hidden behind a same-coloured one. D5.2 section 4.3: identities are kept by tracking, not read
off the colour."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from devstages.perception.camera import project
from devstages.perception.multi_tracker import STATIC
from devstages.perception.scene_blobs import ColourBlob, merge_blobs, touches

EYES = ("left", "right")


def merge_fragments(blobs: list[ColourBlob], bridge: np.ndarray,
                     reach_px: int = 3) -> list[ColourBlob]:
    """Same-coloured components within a few pixels, both touching the demonstrator (`bridge`:
    its skin and shirt), are one object cut by an arm in front. Two with only table between
    them are two objects of one colour."""
    out: list[ColourBlob] = []
    for blob in sorted(blobs, key=lambda b: -b.area_px):
        for k, kept in enumerate(out):
            a, b = kept.bbox_px, blob.bbox_px
            if kept.colour == blob.colour and a[0] - reach_px <= b[2] and \
                    b[0] - reach_px <= a[2] and a[1] - reach_px <= b[3] and \
                    b[1] - reach_px <= a[3] and touches(bridge, kept, reach_px) and \
                    touches(bridge, blob, reach_px):
                out[k] = merge_blobs(kept, blob)
                break
        else:
            out.append(blob)
    return out


def stereo_measurements(blobs: dict, palette, triangulate, tracks, pairing_prior: float,
                        gap_m: float) -> tuple[list, list]:
    """([(colour, point_m)], [{"left": blob, "right": blob}]): each colour's blobs paired across
    the eyes by least total ray gap. Where two same-coloured objects lie on one line of the image
    both pairings have nearly meeting rays and the wrong one puts two phantoms where no object
    was, so the pairing also prefers points near the colour's tracks (`tracks`), or, with none
    yet, at the height of the unambiguous objects. `triangulate(uv_left, uv_right)` -> RayPoint
    or None."""
    measurements, pair_blobs, ambiguous = [], [], []
    for colour in palette:
        left = [b for b in blobs["left"] if b.colour == colour]
        right = [b for b in blobs["right"] if b.colour == colour]
        if not left or not right:
            continue
        rays = [[triangulate(a.centroid_px, b.centroid_px) for b in right] for a in left]
        if len(left) > 1 and len(right) > 1:
            ambiguous.append((colour, left, right, rays))
            continue
        _pair(colour, left, right, rays, None, gap_m, measurements, pair_blobs)
    heights = [m[1][2] for m in measurements] or [t.position_m[2] for t in tracks]
    height = float(np.median(heights)) if heights else None
    for colour, left, right, rays in ambiguous:
        tracked = [t.position_m for t in tracks if t.colour == colour]
        if tracked:
            def off(point): return min(min(np.linalg.norm(point - t) for t in tracked), 0.2)
        elif height is not None:
            def off(point): return min(abs(point[2] - height), 0.2)
        else:
            def off(point): return 0.0
        prior = pairing_prior * np.array([[off(r.point_m) if r is not None else 0.0
                                           for r in row] for row in rays])
        _pair(colour, left, right, rays, prior, gap_m, measurements, pair_blobs)
    return measurements, pair_blobs


def _pair(colour, left, right, rays, prior, gap_m, measurements, pair_blobs) -> None:
    """Least total ray gap (plus `prior`, m) pairing, gated on the gap alone."""
    gap = np.array([[r.gap_m if r is not None else 1e3 for r in row] for row in rays])
    cost = gap if prior is None else gap + prior
    for i, j in zip(*linear_sum_assignment(cost)):
        if gap[i, j] <= gap_m:
            measurements.append((colour, rays[i][j].point_m))
            pair_blobs.append({"left": left[i], "right": right[j]})


def behind_its_colour(track, blobs: dict, skins: dict, eye_poses: dict, intrinsics: dict,
                      touch_px: int) -> bool:
    """A still object not seen whose place lies, in both eyes, inside a blob of its own colour
    that no skin touches: it is merged in the image with a same-coloured neighbour (one in
    front of the other), not covered by the hand."""
    if track.state != STATIC:
        return False
    for eye in EYES:
        uv = project(track.position_m, eye_poses[eye], intrinsics[eye])[0][0]
        if not np.all(np.isfinite(uv)):
            return False
        u, v = int(uv[0]), int(uv[1])
        inside = [b for b in blobs[eye] if b.colour == track.colour
                  and b.bbox_px[0] <= u <= b.bbox_px[2] and b.bbox_px[1] <= v <= b.bbox_px[3]
                  and b.crop[v - b.bbox_px[1], u - b.bbox_px[0]]]
        if not inside or any(touches(skins[eye], b, touch_px) for b in inside):
            return False
    return True
