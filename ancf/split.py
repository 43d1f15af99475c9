"""The paper's split iteration (section 2.5, eqs. 40-57) on any linear system with the boom's constraints.

Statics (eq. 37) and every Newmark step (eq. 62) have the form, in fixed-frame displacements
u = e - e0(phi) and with our lambda (minus the paper's),

    A_g u = b + Q_M(e) - C_e(e)^T lambda,    C(e) = 0,    A_g = P A P^T   (A = K, or K_bar of eq. 62)

with A constant in the floating frame. Split by eq. 40 into e_D (N1: A1's r, r_y3 and A2's r) and
e_R (N2), with X = A1's and A2's r_y1, r_y2 the four coordinates of e_R that forces act on, eq. 51
condenses exactly onto (u_D, X, lambda) (`Condensation` once per A, `Condensed` at an angle):

    u_R = y0 + Y u_D + Z f_R(X, u_D, lambda),    S u_D + T f_R = h + f_D(X, u_D, lambda).

`paper_split` is the paper's method (its arithmetic in ancf/split.c): the fixed point of eq. 56
(parameter p) on second-order Taylor polynomials in delta = (u_D, lambda), eq. 57, then eqs. 30-36 and
eq. 51's e_D row linearized and solved for delta: an approximation of eq. 37. `condensed_newton` is
exact Newton on the same 18 condensed unknowns, which are eq. 37 without approximation.

The derivation, the blocks and the index sets in full: docs/split_iteration.md.
"""
from __future__ import annotations

import ctypes
import dataclasses
from dataclasses import dataclass

import numpy as np

from . import band, compiled
from . import constraints as cons
from . import stopping
from .assembly import BoomModel

N_DEPENDENT = 7
# positions in the 12 local coordinates [A1 r, A1 r_y, A2 r, A2 r_y] (ancf.constraints.local_dofs)
D_LOCAL = np.array([0, 1, 2, 5, 6, 7, 8], dtype=np.int64)   # N1 of eq. 40: A1 r1 r2 r3, A1 r_y3, A2 r1 r2 r3
X_LOCAL = np.array([3, 4, 9, 10], dtype=np.int64)            # A1 r_y1 r_y2, A2 r_y1 r_y2: the forced part of N2
D_LOCAL.setflags(write=False)                                # ancf/split.c reads both through their addresses
X_LOCAL.setflags(write=False)


def check_p(p) -> float:
    """The paper's splitting parameter (eqs. 52-56): K_R1^R = K_R^R / (1 - p), p in [0, 1)."""
    if isinstance(p, bool) or not isinstance(p, (int, float, np.floating, np.integer)) or not 0.0 <= p < 1.0:
        raise ValueError(f"p must be a number in [0, 1) (the paper's splitting parameter of eqs. 52-56: "
                         f"p = 0 is the full step and the default, p near 1 relaxes it), got {p!r}")
    return float(p)


def dependent_dofs(model: BoomModel) -> np.ndarray:
    """N1 of eq. 40 as global indices, in the paper's order e1, e2, e3, e9, e13, e14, e15."""
    return cons.local_dofs(model)[D_LOCAL]


def forced_rest_dofs(model: BoomModel) -> np.ndarray:
    """X: A1's r_y1, r_y2 and A2's r_y1, r_y2, the coordinates of N2 that a force of eq. 29 or 30 acts on."""
    return cons.local_dofs(model)[X_LOCAL]


@dataclass(frozen=True)
class Condensation:
    """A (floating frame) split by eq. 40, with A_RR factorized once (eqs. 43-46)."""

    n_dof: int
    dependent: np.ndarray     # e_D, global indices
    rest: np.ndarray          # e_R, global indices
    rest_factor: band.Cholesky  # A_RR = L L^T (A_RR^{-1} x: rest_factor.solve(x))
    A_DR: np.ndarray          # 7 x n_R
    Y: np.ndarray             # -A_RR^{-1} A_RD, n_R x 7
    Z: np.ndarray             # A_RR^{-1} E_X, n_R x 4
    S: np.ndarray             # A_DD + A_DR Y (7 x 7)
    T: np.ndarray             # A_DR Z (7 x 4)
    forced: np.ndarray        # positions of X within e_R
    blocks: compiled.Split    # the arrays above as ancf/split.c reads them

    @staticmethod
    def of(n_dof, dependent, rest, rest_factor, A_DR, Y, Z, S, T, forced) -> "Condensation":
        """The Condensation of these arrays (made contiguous, int64 and float64) with their `blocks`."""
        ints = [np.ascontiguousarray(x, dtype=np.int64) for x in (dependent, rest, forced)]
        floats = [np.ascontiguousarray(x, dtype=float) for x in (A_DR, Y, Z, S, T)]
        (dependent, rest, forced), (A_DR, Y, Z, S, T) = ints, floats
        blocks = compiled.Split(rest.size, rest.ctypes.data, dependent.ctypes.data, forced.ctypes.data,
                                D_LOCAL.ctypes.data, X_LOCAL.ctypes.data, *(x.ctypes.data for x in floats))
        return Condensation(n_dof, dependent, rest, rest_factor, A_DR, Y, Z, S, T, forced, blocks)


def condense(A: band.Band, model: BoomModel) -> Condensation:
    """Factorize A_RR of a floating-frame matrix A (symmetric positive definite once e_D is held; banded,
    ancf.band) and the small blocks of the condensed eq. 51."""
    D = dependent_dofs(model)
    R = np.setdiff1d(np.arange(model.n_dof), D)
    forced = np.searchsorted(R, forced_rest_dofs(model))
    A_RR = band.cholesky(A.principal(R), "A_RR of eq. 43 (the matrix with e_D, A1's and A2's pins, held)")
    A_DR = A.entries(D, R)
    Y = -A_RR.solve(A_DR.T)
    E = np.zeros((R.size, 4))
    E[forced, np.arange(4)] = 1.0
    Z = A_RR.solve(E)
    S = A.entries(D, D) + A_DR @ Y
    return Condensation.of(n_dof=model.n_dof, dependent=D, rest=R, rest_factor=A_RR, A_DR=A_DR, Y=Y,
                           Z=Z, S=0.5 * (S + S.T), T=A_DR @ Z, forced=forced)


@dataclass(frozen=True)
class Condensed:
    """The condensed eq. 51 at one angle in the fixed frame (module doc; docs/split_iteration.md)."""

    x0: np.ndarray            # the rigid configuration's 12 local coordinates, E^T e0(phi)
    y0_bar: np.ndarray        # A_RR^{-1} b_R, floating frame (for the whole of e_R)
    y0_X: np.ndarray          # (4)
    Y_X: np.ndarray           # (4 x 7)
    Z_X: np.ndarray           # (4 x 4)
    S: np.ndarray             # (7 x 7)
    T: np.ndarray             # (7 x 4)
    h: np.ndarray             # (7)
    P_D: np.ndarray           # turns e_D
    P_X: np.ndarray           # turns X
    phi: float                # the boom angle of the constraints (eqs. 34, 35)
    constraints: cons.Constraints


def at_angle(c: Condensation, R, x0, b_bar, phi, boom) -> Condensed:
    """Turn the floating-frame blocks by R = R(phi) (ancf/split.c condensed_turn: P_D, P_X turn e_D and X;
    Y_X = P_X Y[X] P_D^T, Z_X = P_X Z[X] P_X^T, S = P_D S P_D^T, T = P_D T P_X^T); b_bar is the right side b in
    the floating frame."""
    P_D, P_X, Y_X, Z_X, S, T = (np.empty(shape) for shape in ((7, 7), (4, 4), (4, 7), (4, 4), (7, 7), (7, 4)))
    compiled.library().condensed_turn(ctypes.byref(c.blocks), float(R[0, 0]), float(R[1, 0]),
                                      *(x.ctypes.data for x in (P_D, P_X, Y_X, Z_X, S, T)))
    q = Condensed(x0=x0, y0_bar=None, y0_X=None, Y_X=Y_X, Z_X=Z_X, S=S, T=T, h=None, P_D=P_D, P_X=P_X,
                  phi=float(phi), constraints=cons.Constraints.of(boom))
    return with_load(c, q, b_bar)


def with_load(c: Condensation, q: Condensed, b_bar) -> Condensed:
    """q with another right side b_bar (floating frame): the blocks that depend on b (ancf/split.c
    condensed_load: y0_X = P_X y0[X], h = P_D (b_D - A_DR y0)), one solve with A_RR, y0 = A_RR^{-1} b_R."""
    b = np.ascontiguousarray(b_bar, dtype=float)
    y0, y0_X, h = c.rest_factor.solve(b[c.rest]), np.empty(4), np.empty(N_DEPENDENT)
    compiled.library().condensed_load(ctypes.byref(c.blocks), *(x.ctypes.data for x in (q.P_D, q.P_X, b, y0, y0_X, h)))
    return dataclasses.replace(q, y0_bar=y0, y0_X=y0_X, h=h)


def displacement(c: Condensation, q: Condensed, u_D, f_X) -> np.ndarray:
    """u = e - e0 in the floating frame: e_D = P_D^T u_D given, e_R from its row of eq. 51 with the forces f_X,
    y0 + Y e_D + Z P_X^T f_X (ancf/split.c condensed_displacement)."""
    u = np.empty(c.n_dof)
    u_D, f_X = (np.ascontiguousarray(x, dtype=float) for x in (u_D, f_X))
    compiled.library().condensed_displacement(ctypes.byref(c.blocks),
                                              *(x.ctypes.data for x in (q.P_D, q.P_X, q.y0_bar, u_D, f_X, u)))
    return u


def _local(q: Condensed, u_D, X):
    """The 12 local coordinates from e_D and X (A2's r_y3 carries no force and stays rigid here)."""
    x = q.x0.copy()
    x[D_LOCAL] += u_D
    x[X_LOCAL] += X
    return x


# --- exact Newton on the condensed equations -------------------------------------------------------

def condensed_newton(q: Condensed, u_D, X, lam, max_iter=25):
    """Newton on the condensed eq. 37 (or eq. 62): F1 = X - y0_X - Y_X u_D - Z_X f_R = 0,
    F2 = S u_D + T f_R - h - f_D = 0, C = 0 (exact tangent: constraint curvature and moment
    stiffness). Returns u_D, X, lambda, f_R, the
    iterations and whether it converged: its step (u_D, X, lambda, each block relative to itself)
    reached round-off, or stagnated below STUCK (ancf.stopping). Whether the result solves eq. 37 is
    judged on the full equations (ancf.statics)."""
    u_D, X, lam = u_D.copy(), X.copy(), lam.copy()
    n = N_DEPENDENT + 4 + cons.N_CONSTRAINTS
    force_scale = max(np.abs(q.S).max(), 1.0)         # balances the force rows against the others
    stagnant, converged, previous = stopping.Stagnation(**stopping.NEWTON), False, np.inf
    for it in range(1, max_iter + 1):
        C, J, g, G = q.constraints.terms(_local(q, u_D, X), lam, q.phi, exact=True)
        f_R, f_D = g[X_LOCAL], g[D_LOCAL]
        F1 = X - q.y0_X - q.Y_X @ u_D - q.Z_X @ f_R
        F2 = q.S @ u_D + q.T @ f_R - q.h - f_D
        G_RD, G_RX = G[np.ix_(X_LOCAL, D_LOCAL)], G[np.ix_(X_LOCAL, X_LOCAL)]
        G_DD, G_DX = G[np.ix_(D_LOCAL, D_LOCAL)], G[np.ix_(D_LOCAL, X_LOCAL)]
        J_D, J_X = J[:, D_LOCAL], J[:, X_LOCAL]       # dg/dlambda = -J^T
        M = np.zeros((n, n))
        M[:4, :7] = -q.Y_X - q.Z_X @ G_RD
        M[:4, 7:11] = np.eye(4) - q.Z_X @ G_RX
        M[:4, 11:] = q.Z_X @ J_X.T
        M[4:11, :7] = (q.S + q.T @ G_RD - G_DD) / force_scale
        M[4:11, 7:11] = (q.T @ G_RX - G_DX) / force_scale
        M[4:11, 11:] = (J_D.T - q.T @ J_X.T) / force_scale
        M[11:, :7], M[11:, 7:11] = J_D, J_X
        step = np.linalg.solve(M, -np.concatenate([F1, F2 / force_scale, C]))
        u_D += step[:7]
        X += step[7:11]
        lam += step[11:]
        size = max(stopping.relative(step[:7], u_D), stopping.relative(step[7:11], X),
                   stopping.relative(step[11:], lam))
        if stopping.newton_converged(size, previous) or (stagnant(size) and size <= stopping.STUCK):
            converged = True
            break
        previous = size
    f_R = q.constraints.terms(_local(q, u_D, X), lam, q.phi, exact=False)[2][X_LOCAL]
    return u_D, X, lam, f_R, it, converged


# --- the paper's method ---------------------------------------------------------------------------

PAPER_SPLIT_TOL, PAPER_SPLIT_MAX_ITER = 1e-13, 2000     # the fixed point of eq. 56: when it has settled


def rule(p=0.0, tol=PAPER_SPLIT_TOL, max_iter=PAPER_SPLIT_MAX_ITER) -> compiled.SplitRule:
    """split.c's SplitRule: p (eqs. 52-56), and when the fixed point of eq. 56 stops (ancf.stopping's linear rule)."""
    return compiled.SplitRule(check_p(p), tol, max_iter, **stopping.LINEAR, stuck=stopping.STUCK)


def paper_split(q: Condensed, p=0.0, tol=PAPER_SPLIT_TOL, max_iter=PAPER_SPLIT_MAX_ITER):
    """The paper's split iteration (module doc; docs/split_iteration.md), defined in ancf/split.c: the fixed
    point of eq. 56 on the second-order coefficients of X in delta = (u_D, lambda), then the e_D row of eq. 51
    and eqs. 30-36 with eq. 57 put in, linearized at delta = 0 and solved for delta. Returns u_D, X, lambda,
    f_R (all at the solved delta; f_R from the second-order series), the number of iterations of eq. 56 and
    whether its fixed point settled within max_iter: every coefficient's change below tol of its size, or
    stagnant at round-off below STUCK (ancf.stopping's linear rule)."""
    keep = [np.ascontiguousarray(a, dtype=float) for a in (q.x0, q.y0_X, q.Y_X, q.Z_X, q.S, q.T, q.h)]
    px, py = q.constraints.pin(q.phi)
    problem = compiled.Condensed(*(a.ctypes.data for a in keep), q.constraints.hinge_offset, q.constraints.moment,
                                 float(px), float(py), D_LOCAL.ctypes.data, X_LOCAL.ctypes.data)
    u_D, X, lam, f_R = np.empty(N_DEPENDENT), np.empty(4), np.empty(cons.N_CONSTRAINTS), np.empty(4)
    settled = np.zeros(1, dtype=np.int64)
    it = compiled.library().paper_split(ctypes.byref(problem), ctypes.byref(rule(p, tol, max_iter)), u_D.ctypes.data,
                                        X.ctypes.data, lam.ctypes.data, f_R.ctypes.data, settled.ctypes.data)
    if it < 0:
        raise np.linalg.LinAlgError("the split iteration's linearized e_D row and constraints (eqs. 51, 30-36) are "
                                    "singular at this angle")
    return u_D, X, lam, f_R, it, bool(settled[0])
