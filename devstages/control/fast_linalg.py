"""np.linalg.solve and np.linalg.lstsq for the small systems the control loops solve each step
(2x2 to 7x7): the LAPACK routines numpy calls, called directly, so the same numbers without
numpy's checks and error-state set-up, which cost more than the solve itself at these sizes.

A system the routine fails on (singular, non-finite, an SVD that does not converge) is solved
again by numpy itself, which raises as it always did (after numpy's warning of an invalid
value); the control loops' damped systems never are.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy's own LAPACK gufuncs (private: a numpy without them gets numpy's functions)
    from numpy.linalg import _umath_linalg
except ImportError:  # pragma: no cover - depends on the numpy installed
    _umath_linalg = None
_SOLVE1 = getattr(_umath_linalg, "solve1", None)
_LSTSQ = getattr(_umath_linalg, "lstsq", None)  # numpy 2's one least-squares gufunc

_EPS = float(np.finfo(np.float64).eps)


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve(a, b) of a square float64 matrix and a vector."""
    if _SOLVE1 is None:  # pragma: no cover
        return np.linalg.solve(a, b)
    x = _SOLVE1(a, b, signature="dd->d")
    if not math.isfinite(x.dot(x)):
        return np.linalg.solve(a, b)
    return x


def lstsq_solution(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.lstsq(a, b, rcond=None)[0] of a float64 matrix and a vector."""
    m, n = a.shape
    if m == 0 or n == 0 or _LSTSQ is None:
        return np.linalg.lstsq(a, b, rcond=None)[0]
    x = _LSTSQ(a, b[:, None], _EPS * max(m, n), signature="ddd->ddid")[0]
    x = x.squeeze(axis=-1).copy()
    if not math.isfinite(x.dot(x)):
        return np.linalg.lstsq(a, b, rcond=None)[0]
    return x
