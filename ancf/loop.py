"""The compiled Newmark loop's Python side (ancf/newmark_loop.c, built and loaded by ancf.compiled): the Problem it
reads, set up for one Newmark step size, method and model order, with the arrays behind its pointers, and one call
per interval between velocity jumps (ancf.dynamics.simulate runs it; docs/newmark_step.md the step it takes).
"""
from __future__ import annotations

import ctypes

import numpy as np

from . import band, compiled, split, stopping
from . import constraints as cons
from .statics import ConvergenceError

BETA, GAMMA = 0.25, 0.5       # eqs. 59, 60 (and after eq. 61): the trapezoidal rule, no numerical damping
CONSTRAINT_TOL = 1e-14        # a step's |C| <= CONSTRAINT_TOL L (and |F| <= tol L)


def _csr(triple: tuple, keep: list) -> compiled.Csr:
    """A Csr of band.csr's (indptr, indices, data), kept alive in keep. The zeros are dropped: those the
    element blocks bring (most of the scalar mass's: r_y and r_z do not couple with r and r_x) and L's band's."""
    keep += triple
    return compiled.Csr(*(a.ctypes.data for a in triple))


class Loop:
    """The compiled loop (ancf/newmark_loop.c) set up for one Newmark, method and model order: the
    Problem it reads and the arrays behind its pointers (kept alive here). split_p: each step by the
    paper's split iteration with that p (ancf/split.c, on A split by eq. 40: Newmark.split), not Newton."""

    def __init__(self, nm, exact: bool, tol: float, max_iter: int, sigma, split_p: float | None = None):
        model, keep = nm.model, []

        def ptr(array, dtype=float):
            array = np.ascontiguousarray(array, dtype=dtype)
            keep.append(array)
            return array.ctypes.data
        zero = compiled.Csr(None, None, None)
        stagnation = stopping.NEWTON if exact else stopping.LINEAR          # ancf.stopping.Stagnation's rules
        self.problem = compiled.Problem(
            n_vec=4 * model.n_nodes, lower=_csr(nm.lower, keep), upper=_csr(nm.upper, keep),
            inv_diag=ptr(nm.inv_diag),
            mass=_csr(band.csr(model.mass_scalar), keep),
            weight=ptr(model.weight_scalar), Z=_csr(band.csr(nm.Z), keep), W=ptr(nm.W), local=ptr(nm.local, np.int64),
            e0_bar=ptr(nm.e0_bar), second_order=int(sigma is not None),
            k_load=_csr(band.csr(sigma.k_load), keep) if sigma is not None else zero,
            k_pin=_csr(band.csr(sigma.k_pin), keep) if sigma is not None else zero,
            gravity=model.boom.gravity, hinge_offset=model.boom.hinge_offset, moment=model.boom.bending_moment,
            length=model.boom.length, h=nm.dt, beta=BETA, gamma=GAMMA, tol=tol, constraint_tol=CONSTRAINT_TOL,
            max_iter=max_iter, exact=int(exact), tip=12 * model.tip_node, stuck=stopping.STUCK, **stagnation)
        if split_p is not None:
            c = nm.split
            p = self.problem
            p.split, p.split_rule, p.split_blocks = 1, split.rule(split_p), c.blocks
            keep.append(c)                                   # the arrays behind c.blocks
            lower, upper, inv_diag = c.rest_factor.sweeps()
            p.rest_lower, p.rest_upper, p.rest_inv_diag = _csr(lower, keep), _csr(upper, keep), ptr(inv_diag)
        self.keep, self.nm, self.exact, self.split_p = keep, nm, exact, split_p
        self.work = np.empty(6 * model.n_dof)
        self.fail = np.zeros(3)
        self.lib = compiled.library()

    def run(self, t, phi, e, v, a, lam, w, residual, iterations, multipliers, sigma_u=None) -> None:
        """Steps from level 0 of t, phi (s, rad) to the last: e, v, a, lam (contiguous, float) updated in
        place; w, residual, iterations (int64), multipliers filled at rows 1 .. len(t) - 1. The C writes
        through these arrays' addresses, so each is checked for its type, layout and size first."""
        n, k = self.nm.model.n_dof, t.size
        arrays = (("t", t, float, k), ("phi", phi, float, k), ("e", e, float, n), ("v", v, float, n),
                  ("a", a, float, n), ("lam", lam, float, cons.N_CONSTRAINTS), ("w", w, float, k),
                  ("residual", residual, float, k), ("iterations", iterations, np.int64, k),
                  ("multipliers", multipliers, float, k * cons.N_CONSTRAINTS), ("sigma_u", sigma_u, float, n))
        for name, x, dtype, size in arrays:
            if x is not None and not (isinstance(x, np.ndarray) and x.dtype == dtype and x.flags.c_contiguous
                                      and x.size == size):
                raise ValueError(f"the compiled loop's {name} must be a contiguous {np.dtype(dtype).name} array "
                                 f"of {size} values")
        levels = [np.cos(phi), np.sin(phi), *self.nm.constraints.pin(phi)]
        lv = compiled.Levels(*(x.ctypes.data for x in levels))
        failed = self.lib.newmark_steps(
            ctypes.byref(self.problem), ctypes.byref(lv), t.size - 1, e.ctypes.data, v.ctypes.data,
            a.ctypes.data, lam.ctypes.data, None if sigma_u is None else sigma_u.ctypes.data, w.ctypes.data,
            residual.ctypes.data, iterations.ctypes.data, multipliers.ctypes.data, self.work.ctypes.data,
            self.fail.ctypes.data)
        if failed:
            code, f_res, c_res = self.fail
            at = f"t = {t[failed]:.9g} s (phi = {phi[failed]:.9g} rad)"
            if code == -2 and self.split_p is not None:
                raise ConvergenceError(f"split-iteration: the linearized e_D row and constraints (eqs. 51, 30-36) "
                                       f"are singular at {at}")
            if code == -2:
                raise ConvergenceError(f"singular step matrix at {at}: a zero pivot")
            if code == -3:
                raise ConvergenceError(f"split-iteration: the fixed point of eq. 56 did not settle at {at} in "
                                       f"{split.PAPER_SPLIT_MAX_ITER} iterations, p = {self.split_p:g}; a p nearer 0 "
                                       "settles faster")
            L = self.nm.model.boom.length
            raise ConvergenceError(
                f"{'newton' if self.exact else 'frozen-tangent'} step did not converge at {at} after "
                f"{self.problem.max_iter} iterations: residual {f_res:.3e} m (tolerance "
                f"{self.problem.tol * L:.1e} m), constraint residual {c_res:.3e} (tolerance {CONSTRAINT_TOL * L:.1e})")


METHODS = ("newton", "frozen-tangent", "split-iteration")


def loop(nm, method: str, tol: float, max_iter: int, sigma, p: float) -> Loop:
    """The compiled loop of a method: Newton (exact tangent), the frozen tangent, or the paper's split
    iteration with its p. tol and max_iter are Newton's; the split iteration's fixed point has its own
    (ancf.split.rule)."""
    if method == "split-iteration":
        return Loop(nm, True, tol, max_iter, sigma, split_p=p)
    return Loop(nm, method == "newton", tol, max_iter, sigma)
