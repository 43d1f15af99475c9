"""The solver's public API: a boom in, a tip deflection or a luffing run out (README, "From Python").

Three functions on problem.boom.Boom, each checking its arguments with one line naming what is wrong
(a ValueError; problem.boom.ProblemError for the boom):

- static_deflection: w at one boom angle (eq. 37), by Newton or the paper's split iteration (section 2.5);
- luffing: the luffing motion (eqs. 58-62 by Newmark), w(t) and phi(t);
- natural_frequencies: the first natural frequencies about phi.

They are what `python -m ancf` runs; the campaign uses the modules below them for what it keeps besides.
"""
from __future__ import annotations

import math

import numpy as np

from problem import checks
from problem import luffing as motions
from problem.boom import PAPER, Boom, check_angle_deg

from . import modes, statics
from .assembly import DEFAULT_ELEMENT, assemble
from .dynamics import DynamicResult, simulate


def _profile(name) -> motions.Profile:
    return motions.PROFILES[checks.keyed("profile", lambda v: checks.one_of(v, motions.PROFILES, "profile"), name)]


def static_deflection(boom: Boom = PAPER, angle_deg: float = 0.0, nodes: int = 28, element: str = DEFAULT_ELEMENT,
                      method: str = "newton", p: float = 0.0, second_order: bool = False) -> float:
    """The tip deflection w (m, BENCHMARK.md section 5) of the static equilibrium at the boom angle angle_deg.

    method: "newton" (exact Newton on eq. 37), "split-iteration" (the paper's, with its splitting parameter p)
    or "partitioned-newton"; second_order: with the geometric stiffness of the axial force (Newton only; not
    the paper's model, ancf/geometric.py)."""
    phi = math.radians(check_angle_deg(angle_deg))
    method = statics.check_method(method)
    if second_order and method != "newton":
        raise ValueError(f"second_order=True is solved by Newton only, not by {method}")
    model = assemble(boom, nodes, element)
    if method == "newton":
        return statics.static_newton(model, phi, second_order=second_order).tip_deflection
    if method == "split-iteration":
        return statics.split_iteration(model, phi, p=p).tip_deflection
    return statics.partitioned_newton(model, phi).tip_deflection


def luffing(boom: Boom = PAPER, nodes: int = 28, profile: str = "paper", dt: float = 1e-3, t_end: float = 10.0,
            element: str = DEFAULT_ELEMENT, method: str = "newton", p: float = 0.0,
            second_order: bool = False) -> DynamicResult:
    """The luffing motion `profile` (problem/luffing.py: "paper", eq. 65, or "smoothed") from the static state at
    phi(0), by Newmark at steps of at most dt (s) to t_end (s): .t, .phi, .tip_deflection (m), the constraint
    residual and the iterations per step. method: "newton", "frozen-tangent" or "split-iteration" (the paper's,
    splitting parameter p)."""
    motions.check_run(dt, t_end)
    model = assemble(boom, nodes, element)
    return simulate(model, _profile(profile), dt=dt, t_end=t_end, method=method, p=p, second_order=second_order)


def natural_frequencies(boom: Boom = PAPER, nodes: int = 28, count: int = 3, angle_deg: float = 0.0,
                        element: str = DEFAULT_ELEMENT) -> np.ndarray:
    """The first `count` natural frequencies (Hz) of the boom linearized about the boom angle angle_deg, in and
    out of the luffing plane (ancf/modes.py)."""
    checks.keyed("count", lambda v: checks.whole(v, 1), count)
    model = assemble(boom, nodes, element)
    return modes.natural_frequencies(model, math.radians(check_angle_deg(angle_deg)), count)
