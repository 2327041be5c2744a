"""Locally weighted affine regression (LOESS-style), with robustness to gross outliers.

Why robust: a babbling sample whose fixation went wrong (a noisy centroid, an encoder glitch)
is a gross error in the training set, and a local affine fit nearly interpolates the sample
nearest its query, so plain local least squares hands that error to every query next to it.
One Tukey-biweight reweighting of each local fit on leave-one-out residuals (Cleveland 1979's
robustness step, done per query so adding samples stays appending rows; leave-one-out because
an interpolated outlier has a small ordinary residual) gives it no weight when it disagrees
with its neighbours by many times their typical residual, and changes nothing on clean data.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


class LocalLinearRegressor:
    """y(x) from a tricube-weighted affine fit to the k nearest samples (inputs standardised)."""

    def __init__(self, dim_in: int, dim_out: int, *, k: int = 12, ridge: float = 1e-3,
                 robust: bool = True) -> None:
        self.dim_in, self.dim_out = dim_in, dim_out
        self.k = k
        self.ridge = ridge
        self.robust = robust
        self.x = np.empty((0, dim_in))
        self.y = np.empty((0, dim_out))
        self._tree: cKDTree | None = None
        self._scale: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.x)

    def add(self, x, y) -> None:
        x = np.atleast_2d(np.asarray(x, float)).reshape(-1, self.dim_in)
        y = np.atleast_2d(np.asarray(y, float)).reshape(-1, self.dim_out)
        keep = np.all(np.isfinite(x), axis=1) & np.all(np.isfinite(y), axis=1)
        self.x = np.vstack([self.x, x[keep]])
        self.y = np.vstack([self.y, y[keep]])
        self._tree = None

    def _fit_index(self) -> None:
        scale = self.x.std(axis=0) if len(self.x) > 1 else np.ones(self.dim_in)
        self._scale = np.where(scale > 1e-12, scale, 1.0)
        self._tree = cKDTree(self.x / self._scale)

    def neighbours(self, x, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Standardised distances and indices of the k nearest samples, (n, k) each."""
        if self._tree is None:
            self._fit_index()
        xs = np.atleast_2d(np.asarray(x, float))
        k = min(k, len(self.x))
        dist, idx = self._tree.query(xs / self._scale, k=k)
        return dist.reshape(len(xs), k), idx.reshape(len(xs), k)

    def predict(self, x) -> np.ndarray:
        """(dim_out,) for one input, (n, dim_out) for (n, dim_in) inputs; NaN without samples."""
        x = np.asarray(x, float)
        single = x.ndim == 1
        xs = np.atleast_2d(x)
        if len(self.x) == 0:
            out = np.full((len(xs), self.dim_out), np.nan)
            return out[0] if single else out
        dist, idx = self.neighbours(xs, self.k + 1)
        out = np.empty((len(xs), self.dim_out))
        for i in range(len(xs)):
            out[i] = self._local_fit(xs[i], dist[i], idx[i])
        return out[0] if single else out

    def _local_fit(self, x, dist, idx) -> np.ndarray:
        radius = max(float(dist[-1]), 1e-9) * 1.01
        w = (1.0 - (dist / radius) ** 3) ** 3
        xs = (self.x[idx] - x) / self._scale
        ys = self.y[idx]
        if len(idx) < self.dim_in + 2:
            return (w[:, None] * ys).sum(axis=0) / w.sum()
        design = np.hstack([np.ones((len(idx), 1)), xs])
        coef, _ = self._solve(design, ys, w)
        if self.robust and len(idx) >= 2 * (self.dim_in + 1):
            # leave-one-out residuals of an unweighted fit of the neighbourhood: the tricube
            # fit nearly interpolates the sample nearest the query, so an outlier there has a
            # small ordinary residual, but it cannot hide from its neighbours' plane
            flat, leverage = self._solve(design, ys, np.ones(len(idx)))
            residual = np.linalg.norm(ys - design @ flat, axis=1)
            loo = residual / np.maximum(1.0 - leverage, 0.05)
            spread = 6.0 * max(float(np.median(loo)), 1e-12)
            robustness = np.clip(1.0 - (loo / spread) ** 2, 0.0, None) ** 2
            if np.count_nonzero(robustness) >= self.dim_in + 2 and np.any(robustness < 1.0):
                coef, _ = self._solve(design, ys, w * robustness)
        return coef[0]

    def _solve(self, design, ys, w) -> tuple[np.ndarray, np.ndarray]:
        """Weighted ridge fit: coefficients and each sample's leverage (hat-matrix diagonal)."""
        sw = np.sqrt(w)[:, None]
        a, b = design * sw, ys * sw
        reg = self.ridge * np.eye(self.dim_in + 1)
        reg[0, 0] = 0.0
        inverse = np.linalg.inv(a.T @ a + reg)
        leverage = np.einsum("ij,jk,ik->i", a, inverse, a)
        return inverse @ (a.T @ b), leverage
