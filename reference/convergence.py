"""Mesh convergence of a quantity over a family of levels (numpy only, no dolfinx): one rule for the
static and the dynamic reference's own error."""
from __future__ import annotations

import numpy as np

# Roache's safety factor of the grid convergence index with three levels and an observed order.
GCI_SAFETY = 1.25


def richardson(h: np.ndarray, f: np.ndarray) -> tuple[float, float | None]:
    """(extrapolated value, observed order p) of f(h) = f0 + C h^p from three levels h1 > h2 > h3.

    p solves (f1 - f2) / (f2 - f3) = (h1^p - h2^p) / (h2^p - h3^p) (bisection on [0.5, 10]);
    without monotone convergence there is no order: the finest value and p = None.
    """
    (h1, h2, h3), (f1, f2, f3) = h, f
    if (f1 - f2) * (f2 - f3) <= 0.0:
        return f3, None
    ratio = (f1 - f2) / (f2 - f3)
    g = lambda p: (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - ratio
    lo, hi = 0.5, 10.0
    if g(lo) * g(hi) > 0.0:
        return f3, None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0.0 else (lo, mid)
    p = 0.5 * (lo + hi)
    return f3 + (f3 - f2) / ((h2 / h3) ** p - 1.0), p


def finest_error_bound(h, values) -> tuple[float, float | None]:
    """(factor, order): the finest level's error is at most factor * |f_finest - f_next| (per quantity).

    With three levels and an observed order p (`richardson` on the scalars `values`, coarse to fine):
    the grid convergence index, factor = GCI_SAFETY / ((h_2 / h_3)^p - 1). Without an order (two
    levels, or no monotone convergence): factor 1, the last change itself."""
    h, values = np.asarray(h, dtype=float), np.asarray(values, dtype=float)
    if h.size >= 3:
        _, p = richardson(h[-3:], values[-3:])
        if p is not None:
            return GCI_SAFETY / ((h[-2] / h[-1]) ** p - 1.0), p
    return 1.0, None
