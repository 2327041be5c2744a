"""Learning where the right eye really sees what the left eye sees (vertical stereo alignment).

The disparity channels map every left pixel into the right image through the robot's own head
model. The eyes share one tilt, so a head whose eye cameras sit a fraction of a degree askew
(pathway_realistic's, any real robot's) sees a point 1-3 px higher in one eye than the model
predicts, wherever it looks. Slanted outlines then fit best at the wrong disparity, and an
object splits into a 'ghost' part a few pixels of disparity nearer (near objects are then mapped
twice, centimetres apart in depth). No eye movement removes the offset; the robot measures it.

Evidence, independent of the disparity channels it is meant to correct: a colour that makes
exactly one region in each eye, clear of the image border, is one object seen by both eyes.
Along the model's epipolar curve of the left centroid, the depth whose right pixel has the
right centroid's column is the object's; the row difference there is the misalignment. The
estimate is the median of the residuals (partial views and mismatches are outliers), updated
glance by glance.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from devstages.perception.segmentation import components

_DEPTHS_M = 1.0 / np.linspace(1.0 / 0.12, 1.0 / 3.0, 200)  # near to far, even in disparity


@dataclass
class VerticalAlignment:
    """Online estimate of the right image's vertical offset from the head model's mapping."""

    min_area_px: int = 20
    min_samples: int = 4
    max_residual_px: float = 8.0  # further off is a mismatch, not the head
    window: int = 400  # most recent residuals kept (the estimate follows a slow drift)
    residuals_px: list = field(default_factory=list)

    @property
    def offset_px(self) -> float:
        if len(self.residuals_px) < self.min_samples:
            return 0.0
        return float(np.median(self.residuals_px))

    @property
    def samples(self) -> int:
        return len(self.residuals_px)

    def apply(self, geometry):
        """The geometry with the learned offset (the model's mapping, corrected)."""
        return replace(geometry, right_offset_px=(0.0, self.offset_px))

    def observe(self, masks: dict, geometry) -> None:
        """Fold in one stereo pair: its colour masks {eye: {colour: mask}}
        (`stereo_objects.eye_masks`) and `geometry`, the head model at its joint readings."""
        for colour in masks["left"]:
            left = components(masks["left"][colour], colour, min_area_px=self.min_area_px)
            right = components(masks["right"][colour], colour, min_area_px=self.min_area_px)
            if len(left) != 1 or len(right) != 1 or left[0].touches_border \
                    or right[0].touches_border:
                continue
            residual = self._residual_px(left[0].centroid_px, right[0].centroid_px, geometry)
            if residual is not None:
                self.residuals_px.append(residual)
        del self.residuals_px[:-self.window]

    def _residual_px(self, uv_left, uv_right, geometry) -> float | None:
        raw = replace(geometry, right_offset_px=(0.0, 0.0))
        curve = raw.map_left_to_right(np.asarray(uv_left, float)[None], _DEPTHS_M)[:, 0]
        u = curve[:, 0]
        ok = np.isfinite(u)
        if ok.sum() < 2:
            return None
        u, v = u[ok], curve[ok, 1]
        crossing = np.nonzero(np.diff(np.sign(u - uv_right[0])))[0]
        if len(crossing) != 1:
            return None  # the right column is not on the curve between 0.12 and 3 m
        k = crossing[0]
        t = (uv_right[0] - u[k]) / (u[k + 1] - u[k])
        residual = float(uv_right[1] - (v[k] + t * (v[k + 1] - v[k])))
        return residual if abs(residual) <= self.max_residual_px else None

    def message(self) -> dict:
        return {"vertical_offset_px": round(self.offset_px, 3), "samples": self.samples}
