"""The paper's split iteration (section 2.5, eqs. 40-57) on any linear system with the boom's constraints.

Statics (eq. 37) and every Newmark step (eq. 62) have the form, in fixed-frame displacements
u = e - e0(phi) and with our lambda (minus the paper's),

    A_g u = b + Q_M(e) - C_e(e)^T lambda,    C(e) = 0,    A_g = P A P^T   (A = K, or K_bar of eq. 62)

with A constant in the floating frame. Split by eq. 40 into e_D (N1: A1's r, r_y3 and A2's r) and
e_R (N2), with X = A1's and A2's r_y1, r_y2 the four coordinates of e_R that forces act on, eq. 51
condenses exactly onto (u_D, X, lambda) (`Condensation` once per A, `Condensed` at an angle):

    u_R = y0 + Y u_D + Z f_R(X, u_D, lambda),    S u_D + T f_R = h + f_D(X, u_D, lambda).

`paper_split` is the paper's method: the fixed point of eq. 56 (parameter p) on second-order Taylor
polynomials in delta = (u_D, lambda), eq. 57, then eqs. 30-36 and eq. 51's e_D row linearized and
solved for delta: an approximation of eq. 37. `condensed_newton` is exact Newton on the same 18
condensed unknowns, which are eq. 37 without approximation.

The derivation, the blocks and the index sets in full: docs/split_iteration.md.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import band
from . import constraints as cons
from . import stopping
from .assembly import BoomModel

N_DEPENDENT = 7
N_DELTA = N_DEPENDENT + cons.N_CONSTRAINTS          # delta = (u_D, lambda)
# positions in the 12 local coordinates [A1 r, A1 r_y, A2 r, A2 r_y] (ancf.constraints.local_dofs)
D_LOCAL = np.array([0, 1, 2, 5, 6, 7, 8])          # N1 of eq. 40: A1 r1 r2 r3, A1 r_y3, A2 r1 r2 r3
X_LOCAL = np.array([3, 4, 9, 10])                  # A1 r_y1 r_y2, A2 r_y1 r_y2: the forced part of N2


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


def _turn_dependent(R):
    """P restricted to e_D: (A1 r, A1 r_y3, A2 r) turned by R."""
    P = np.zeros((N_DEPENDENT, N_DEPENDENT))
    P[0:3, 0:3] = P[4:7, 4:7] = R
    P[3, 3] = 1.0
    return P


def _turn_forced(R):
    """P restricted to X: two (r_y1, r_y2) pairs turned in the plane."""
    P = np.zeros((4, 4))
    P[0:2, 0:2] = P[2:4, 2:4] = R[:2, :2]
    return P


@dataclass(frozen=True)
class Condensation:
    """A (floating frame) split by eq. 40, with A_RR factorized once (eqs. 43-46)."""

    n_dof: int
    dependent: np.ndarray     # e_D, global indices
    rest: np.ndarray          # e_R, global indices
    solve_rest: object        # x -> A_RR^{-1} x
    A_DR: np.ndarray          # 7 x n_R
    Y: np.ndarray             # -A_RR^{-1} A_RD, n_R x 7
    Z: np.ndarray             # A_RR^{-1} E_X, n_R x 4
    S: np.ndarray             # A_DD + A_DR Y (7 x 7)
    T: np.ndarray             # A_DR Z (7 x 4)
    forced: np.ndarray        # positions of X within e_R


def condense(A: band.Band, model: BoomModel) -> Condensation:
    """Factorize A_RR of a floating-frame matrix A (symmetric positive definite once e_D is held; banded,
    ancf.band) and the small blocks of the condensed eq. 51."""
    D = dependent_dofs(model)
    R = np.setdiff1d(np.arange(model.n_dof), D)
    forced = np.searchsorted(R, forced_rest_dofs(model))
    A_RR = band.cholesky(A.principal(R), "the stiffness with A1's and A2's pins held (A_RR of eq. 43)")
    A_DR = A.entries(D, R)
    Y = -A_RR.solve(A_DR.T)
    E = np.zeros((R.size, 4))
    E[forced, np.arange(4)] = 1.0
    Z = A_RR.solve(E)
    S = A.entries(D, D) + A_DR @ Y
    return Condensation(n_dof=model.n_dof, dependent=D, rest=R, solve_rest=A_RR.solve, A_DR=A_DR, Y=Y,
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
    """Turn the floating-frame blocks by R = R(phi); b_bar is the right side b in the floating frame."""
    P_D, P_X = _turn_dependent(R), _turn_forced(R)
    q = Condensed(x0=x0, y0_bar=None, y0_X=None, Y_X=P_X @ c.Y[c.forced] @ P_D.T,
                  Z_X=P_X @ c.Z[c.forced] @ P_X.T, S=P_D @ c.S @ P_D.T, T=P_D @ c.T @ P_X.T,
                  h=None, P_D=P_D, P_X=P_X, phi=float(phi), constraints=cons.Constraints.of(boom))
    return with_load(c, q, b_bar)


def with_load(c: Condensation, q: Condensed, b_bar) -> Condensed:
    """q with another right side b_bar (floating frame): the blocks that depend on b, one solve with A_RR."""
    y0 = c.solve_rest(b_bar[c.rest])
    return dataclasses.replace(q, y0_bar=y0, y0_X=q.P_X @ y0[c.forced], h=q.P_D @ (b_bar[c.dependent] - c.A_DR @ y0))


def displacement(c: Condensation, q: Condensed, u_D, f_X) -> np.ndarray:
    """u = e - e0 in the floating frame: e_D given, e_R from its row of eq. 51 with the forces f_X."""
    u = np.empty(c.n_dof)
    u[c.dependent] = q.P_D.T @ u_D
    u[c.rest] = q.y0_bar + c.Y @ u[c.dependent] + c.Z @ (q.P_X.T @ f_X)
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


# --- quadratic polynomials in delta = (u_D, lambda) ------------------------------------------------

@dataclass(frozen=True)
class Quadratic:
    """m polynomials c + g delta + delta^T H delta / 2 in the 14 variables delta (real or complex)."""

    c: np.ndarray      # (m,)
    g: np.ndarray      # (m, 14)
    H: np.ndarray      # (m, 14, 14), symmetric

    @staticmethod
    def constant(c):
        c = np.atleast_1d(np.asarray(c, dtype=float))
        return Quadratic(c, np.zeros((c.size, N_DELTA)), np.zeros((c.size, N_DELTA, N_DELTA)))

    @staticmethod
    def variables(first, count):
        """delta[first:first+count] as polynomials."""
        p = Quadratic.constant(np.zeros(count))
        p.g[np.arange(count), first + np.arange(count)] = 1.0
        return p

    def __add__(self, o):
        return Quadratic(self.c + o.c, self.g + o.g, self.H + o.H)

    def scale(self, s):
        return Quadratic(s * self.c, s * self.g, s * self.H)

    def map(self, A):
        """A @ p for a matrix A (k x m)."""
        return Quadratic(A @ self.c, A @ self.g, np.einsum("km,mij->kij", A, self.H))

    def times(self, o):
        """The elementwise product, truncated to second order."""
        outer = np.einsum("mi,mj->mij", self.g, o.g)
        return Quadratic(self.c * o.c, self.c[:, None] * o.g + o.c[:, None] * self.g,
                         self.c[:, None, None] * o.H + o.c[:, None, None] * self.H + outer + outer.transpose(0, 2, 1))

    def __getitem__(self, k):
        return Quadratic(self.c[k], self.g[k], self.H[k])

    def __call__(self, d):
        return self.c + self.g @ d + 0.5 * np.einsum("mij,i,j->m", self.H, d, d)


def _stack(*ps):
    return Quadratic(np.concatenate([p.c for p in ps]), np.concatenate([p.g for p in ps]),
                     np.concatenate([p.H for p in ps]))


def _packed(p: "Quadratic") -> np.ndarray:
    """The coefficients of m polynomials as one (m, 1 + 14 + 14^2) array: c, g, then H row by row."""
    return np.concatenate([p.c[:, None], p.g, p.H.reshape(p.c.size, -1)], axis=1)


def _unpacked(X: np.ndarray) -> "Quadratic":
    return Quadratic(X[:, 0], X[:, 1:1 + N_DELTA], X[:, 1 + N_DELTA:].reshape(-1, N_DELTA, N_DELTA))


def _moment(q: Condensed, X):
    """The moment of eq. 29 on A2's r_y1, r_y2 to second order in delta, from X = Xc + Xg delta +
    delta^T XH delta / 2 (packed, `_packed`). As a complex number Q_1 + i Q_2 = i M_B / w with
    w = r_y1 - i r_y2 at A2 (our way of writing eq. 29), and 1 / (w0 + d) = 1 / w0 - d / w0^2 + d^2 / w0^3
    + O(d^3). Returns the two components' coefficients, packed."""
    w = X[2] - 1j * X[3]                                 # c, g, H of w - (x0_9 - i x0_10)
    w0 = (q.x0[9] - 1j * q.x0[10]) + w[0]
    k = 1j * q.constraints.moment
    m = (-k / w0**2) * w                                 # g = -k wg / w0^2, H = -k wH / w0^2 + ..
    m[0] = k / w0
    wg = w[1:1 + N_DELTA]
    m[1 + N_DELTA:] += ((2 * k / w0**3) * (wg[:, None] * wg)).ravel()  # .. + 2 k / w0^3 wg wg^T
    out = np.empty((2, m.size))
    out[0], out[1] = m.real, m.imag
    return out


def _arm_force(q: Condensed, u_D: Quadratic, lam: Quadratic) -> Quadratic:
    """-C_e^T lambda on A1's r_y1, r_y2: lambda_1 (r_2, -r_1) at A1, the columns of eq. 30 in
    Constraints.jacobian as polynomials in delta (exact at second order: eq. 30 is bilinear)."""
    r = u_D[0:3] + Quadratic.constant(q.x0[0:3])
    return _stack(lam[0:1].times(r[1:2]), lam[0:1].times(r[0:1]).scale(-1.0))


def _relative_change(change, value) -> float:
    """The largest change of a coefficient of the series relative to the coefficient's size (the
    largest over the 4 components of X), 0 where the change vanishes (inf where only the size does)."""
    a, b = np.abs(change).max(axis=0), np.abs(value).max(axis=0)
    moved = a != 0.0
    if not moved.any():
        return 0.0
    a, b = a[moved], b[moved]
    return math.inf if (b == 0.0).any() else float((a / b).max())


def paper_split(q: Condensed, p=0.0, tol=1e-13, max_iter=2000):
    """The paper's split iteration (module doc; docs/split_iteration.md). Returns u_D, X, lambda, f_R (all at the
    solved delta; f_R from the second-order series), the number of iterations of eq. 56 and whether
    its fixed point settled within max_iter: every coefficient's change below tol of its size, or
    stagnant at round-off below STUCK (ancf.stopping)."""
    p = check_p(p)
    u_D = Quadratic.variables(0, N_DEPENDENT)
    lam = Quadratic.variables(N_DEPENDENT, cons.N_CONSTRAINTS)
    fixed = Quadratic.constant(q.y0_X) + u_D.map(q.Y_X)                  # y0_X + Y_X u_D
    arm = _arm_force(q, u_D, lam)                                          # independent of e_R
    Xp = np.zeros((4, 1 + N_DELTA + N_DELTA**2))         # e_R^(0) = e_Rr; X's coefficients packed (`_packed`)
    Zc, Zm = q.Z_X[:, :2], q.Z_X[:, 2:]
    base = _packed(fixed) + Zc @ _packed(arm)            # the part without the moment
    stagnant, settled = stopping.Stagnation(), False
    for it in range(1, max_iter + 1):
        update = base + Zm @ _moment(q, Xp) - Xp        # eq. 56 with p = 0, minus X
        Xp = Xp + (1.0 - p) * update                     # eq. 56
        change = _relative_change(update, Xp)            # every coefficient, term by term
        if change <= tol or (stagnant(change) and change <= stopping.STUCK):           # stationary
            settled = True
            break
    f_R = _stack(arm, _unpacked(_moment(q, Xp)))
    X = _unpacked(Xp)
    Xc, Xg = X.c, X.g
    # the e_D row of eq. 51 and eqs. 30-36, with eq. 57 put in, to first order at delta = 0: there
    # lambda = 0, so f_D = -C_e^T lambda on e_D is C_e(x(0))_D^T (-lambda), and C = C(x(0)) + C_e dx
    x_0 = _local(q, np.zeros(N_DEPENDENT), Xc)
    C0, J = q.constraints.value(x_0, q.phi), q.constraints.jacobian(x_0)
    fD_g = np.hstack([np.zeros((N_DEPENDENT, N_DEPENDENT)), -J[:, D_LOCAL].T])
    C_g = J[:, D_LOCAL] @ u_D.g[:, :] + J[:, X_LOCAL] @ Xg
    rows_c = np.concatenate([q.T @ f_R.c - q.h, C0])
    rows_g = np.vstack([q.S @ u_D.g + q.T @ f_R.g - fD_g, C_g])
    row_scale = np.abs(rows_g).max(axis=1)
    col_scale = np.abs(rows_g / row_scale[:, None]).max(axis=0)
    d = np.linalg.solve(rows_g / row_scale[:, None] / col_scale, -rows_c / row_scale) / col_scale
    return d[:N_DEPENDENT], X(d), d[N_DEPENDENT:], f_R(d), it, settled
