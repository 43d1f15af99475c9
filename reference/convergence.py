"""Mesh convergence of a quantity over a family of levels (numpy only, no dolfinx): the one rule for
the static and the dynamic reference's own error.

`estimate` turns a quantity's values on levels h_1 > h_2 > ... (coarse to fine) into a reference
value and its own estimated relative error:

- three levels or more, converging monotonically with an observed order p: the Richardson value of
  the three finest, its error the finest level's distance to it ("richardson");
- three levels or more without monotone convergence: the finest value, its error the spread of the
  three finest (max - min) / |finest| ("spread"): the levels say the mesh has not settled, and the
  reference is not better known than that;
- two levels: the finest value, its error the last change over (h_1 / h_2)^2 - 1, order 2 assumed,
  not observed ("assumed-order");
- one level: the value, error unknown (NaN, "none").

The error is never 0 unless the levels agree exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Roache's safety factor of the grid convergence index with three levels and an observed order.
GCI_SAFETY = 1.25
ASSUMED_ORDER = 2.0      # Q2 elements' displacement converges at order 2 or better away from singularities
RULES = {"richardson": "Richardson extrapolation of the three finest levels (observed order)",
         "spread": "no monotone convergence: the spread of the three finest levels",
         "assumed-order": f"two levels, order {ASSUMED_ORDER:g} assumed (not observed)",
         "none": "one level: no estimate of its own error"}


@dataclass(frozen=True)
class Estimate:
    value: float              # the reference value: extrapolated, or the finest level's
    error: float              # its own estimated error, relative to |value| (NaN: unknown)
    order: float | None       # the observed order of convergence (None: not observed)
    rule: str                 # the key of RULES that gave `error`

    @property
    def converged(self) -> bool:
        """Monotone convergence was observed (the only rule that needs no assumption)."""
        return self.rule == "richardson"


def estimate(h, f) -> Estimate:
    """The reference value of f on levels h (coarse to fine) and its own error, by the rules above."""
    h, f = np.asarray(h, dtype=float), np.asarray(f, dtype=float)
    if f.size == 0 or f.size != h.size:
        raise ValueError(f"estimate needs one value per level, got {f.size} values for {h.size} levels")
    finest = float(f[-1])
    if f.size == 1:
        return Estimate(finest, math.nan, None, "none")
    if f.size == 2:
        change = abs(f[1] - f[0]) / ((h[0] / h[1]) ** ASSUMED_ORDER - 1.0)
        return Estimate(finest, change / abs(finest), None, "assumed-order")
    w, p = richardson(h[-3:], f[-3:])
    if p is None:
        return Estimate(finest, float(np.ptp(f[-3:])) / abs(finest), None, "spread")
    return Estimate(float(w), abs(finest - w) / abs(w), p, "richardson")


def level_estimate(h, f, index: int) -> Estimate:
    """Level `index` itself as the reference: its distance to `estimate(h, f)` plus that one's error."""
    best = estimate(h, f)
    value = float(np.asarray(f, dtype=float)[index])
    distance = abs(value - best.value) / abs(best.value)
    return Estimate(value, distance + best.error, best.order, best.rule)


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
