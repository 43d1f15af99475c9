"""Second-order ANCF-FFR: the geometric stiffness K_sigma of the axial force (not in the paper).

The paper's strain (eqs. 14-16) is the small (Cauchy) strain of u = S (e - e0) in the floating frame,
so its K (eq. 21) cannot see that an axial force changes the bending stiffness (the P-delta effect).
This module adds the first term that can, and keeps everything else of the model as it is.

Derivation (ours). The Green-Lagrange axial strain of the displacement u(x, y, z) is

    E_xx = u_x,x + 1/2 u_,x . u_,x.

Under the axial stress of the linear solution, taken uniform over the section, sigma_xx = N(x) / A,
the quadratic part adds to the strain energy (eq. 13's integral over the element volume)

    U_sigma = 1/2 int_V N(x) / A  u_,x . u_,x  dV,

and with u_,x = S_,x (e - e0) (eq. 10; S_,x = [s_1,x I, ..., s_8,x I], the x-derivatives of eqs. 3-9)

    U_sigma = 1/2 (e - e0)^T K_sigma (e - e0),   K_sigma = int_V N(x) / A  S_,x^T S_,x  dV = k_sigma (x) I_3,
    (k_sigma)_ij = int_V N(x) / A  s_i,x s_j,x  dV          (8 x 8 per element; 4 x 4 blocks per node).

This is the consistent geometric stiffness for the element's own shape functions (eq. 10), section
terms included (s_3,x = -y / l etc.: the gradients r_y, r_z stretch too). Properties the tests check:
it is symmetric, linear in N and zero for N = 0; being k (x) I_3 it commutes with P = I (x) R(phi),
P K_sigma P^T = K_sigma, so it is the same matrix in the floating and the fixed frame. Left out: the
bending and shear parts of the initial stress and the remaining quadratic strain terms (E_yy, ...,
the shear strains' products), of higher order in the slopes for a slender beam.

Gauss rule: s_i,x s_j,x is of degree 4 in x and 2 in y, z, and N is linear on an element (below), so
3 points along x and 2 in y and z integrate k_sigma exactly (a deformed tangent makes N non-polynomial:
the same rule, then an approximation).

The axial force N(x) by equilibrium of the part of the boom beyond x (ours, statically exact for the
loads of eqs. 25, 29 and the tip mass; the moment M_B has no force):

    N(x) = t(x) . F(x),   F(x) = rho A g (L - x) + m g + [x < |A1A2|] F_A2,

with g = (0, -g, 0) (fixed frame), m the tip mass, F_A2 = -lambda_(34, 35, 36) the pin force on A2
(the constraint force of eqs. 34-36; our lambda's sign, ancf.statics), and t the boom's tangent: the
rigid e_x(phi) in the first pass, the deformed r_x / |r_x| of the previous solution in the next ones.
An axial force from the constitutive law (E A u_x,x) would not do: the nodal r_x is shared at A2, so
the element cannot carry the jump of N that the pin force makes there.

Statics (`newton`): Newton on eq. 37 with K + K_sigma (ancf.statics, ancf.split: exact, the moment
stiffness and the constraint curvature in the tangent), K_sigma from the linear solution; each further
pass (`passes`) recomputes N(x) from the last solution. K + K_sigma is condensed and factorized per
case (it depends on the angle and the tip mass).

Dynamics (`DynamicSigma`, used by ancf.dynamics.simulate(second_order=True)): N(x, t) with the rigid
tangent e_x(phi(t)) and the pin force of the current multipliers, so that
K_sigma(t) = g_x(phi) K_load + F_A2(t) . e_x K_pin with two constant matrices (N = rho A (L - x) + m,
and N = 1 on A1-A2); g_x = -g sin phi. The Newmark matrix A = M / (beta dt^2) + K keeps its one
factorization: K_sigma u goes to the right side of each step at the step's predictor u_hat (the
displacement the step starts from, ancf.dynamics.newmark_step), so the step solves
A u = b - K_sigma u_hat instead of (A + K_sigma) u = b; the difference K_sigma (u - u_hat) is
O(beta dt^2 (a_(n+1) - a_n)), of the order of Newmark's own error. `iterated_step` repeats the step with
u_hat = u until it is stationary (the exact (A + K_sigma) u = b, at one more solve per pass): the tests
compare the two.
"""
from __future__ import annotations

import dataclasses
import time
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from . import constraints as cons
from . import element, split
from . import statics
from .assembly import BoomModel, rotate, unrotate
from .problem import frame

DEFAULT_PASSES = 2          # statics: N(x) from the linear solution, then once from the second-order one (tests measure the next pass)
PIN_FORCE = slice(4, 7)     # lambda of eqs. 34-36: minus the pin force on A2's r


def check_passes(passes) -> int:
    if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)) or passes < 1:
        raise ValueError(f"passes (fixed-point passes on the axial force N(x)) must be a whole number >= 1, "
                         f"got {passes!r}")
    return int(passes)


@lru_cache(maxsize=64)
def _section_products(l: float, h: float, w: float):
    """Gauss points xi_q along x (3) and G_q = w_q int_A s_,x s_,x^T dA / A (3 x 8 x 8), so that
    k_sigma = sum_q N(x_q) G_q; exact for N linear in x (module doc)."""
    xi, y, z, weight = element._gauss_box(3, 2, l, h, w)
    s_x = element.shape_functions(xi, y, z, l)[1]                   # (12, 8)
    G = np.einsum("q,qi,qj->qij", weight / (h * w), s_x, s_x).reshape(3, 4, 8, 8).sum(axis=1)
    xi_x = xi.reshape(3, 4)[:, 0]
    for a in (xi, G):
        a.setflags(write=False)
    return xi_x, G


def gauss_points(model: BoomModel) -> np.ndarray:
    """Axial positions x (m, from A1) of the K_sigma rule, shape (elements, 3)."""
    b = model.boom
    pts = []
    for xa, l in zip(model.x[:-1], np.round(np.diff(model.x), 12)):
        pts.append(xa + _section_products(l, b.height, b.width)[0] * l)
    return np.array(pts)


def scalar_geometric_stiffness(model: BoomModel, N: np.ndarray) -> sp.csc_matrix:
    """k_sigma (4N x 4N; K_sigma = k_sigma (x) I_3) for the axial force N at `gauss_points` (N)."""
    b = model.boom
    N = np.asarray(N, float)
    lengths = np.round(np.diff(model.x), 12)
    if N.shape != (lengths.size, 3):
        raise ValueError(f"N must be given at the {lengths.size} x 3 Gauss points of gauss_points(model), "
                         f"got shape {N.shape}")
    blocks = [np.einsum("q,qij->ij", N[k], _section_products(l, b.height, b.width)[1])
              for k, l in enumerate(lengths)]
    rows, cols = _pattern(model.n_nodes)
    return sp.csc_matrix((np.concatenate([blk.ravel() for blk in blocks]), (rows, cols)),
                         shape=(4 * model.n_nodes,) * 2)


@lru_cache(maxsize=64)
def _pattern(n_nodes: int):
    """Row and column indices of per-element 8 x 8 scalar blocks (element k joins nodes k, k + 1)."""
    idx = [np.arange(4 * k, 4 * k + 8) for k in range(n_nodes - 1)]
    return (np.concatenate([np.repeat(i, 8) for i in idx]), np.concatenate([np.tile(i, 8) for i in idx]))


def geometric_stiffness(model: BoomModel, N: np.ndarray) -> sp.csc_matrix:
    """K_sigma = k_sigma (x) I_3 (12N x 12N), the same in every frame (module doc)."""
    return sp.kron(scalar_geometric_stiffness(model, N), sp.eye(3), format="csc")


def tangent_at(model: BoomModel, e: np.ndarray) -> np.ndarray:
    """Unit tangents r_x / |r_x| of the neutral axis at `gauss_points`, shape (elements, 3, 3)."""
    out = []
    for k, l in enumerate(np.round(np.diff(model.x), 12)):
        xi = _section_products(l, model.boom.height, model.boom.width)[0]
        s_x = element.shape_functions(xi, 0.0, 0.0, l)[1]           # (3, 8)
        r_x = s_x @ e[12 * k:12 * k + 24].reshape(8, 3)
        out.append(r_x / np.linalg.norm(r_x, axis=1, keepdims=True))
    return np.array(out)


def beyond_force(model: BoomModel, pin_force: np.ndarray) -> np.ndarray:
    """F(x) at `gauss_points`: the external force on the part [x, L] (fixed frame), shape (elements, 3, 3)."""
    b = model.boom
    x = gauss_points(model)
    g = np.array([0.0, -b.gravity, 0.0])
    F = (b.density * b.area * (b.length - x) + b.tip_mass)[..., None] * g
    return F + (x < b.pin_distance)[..., None] * np.asarray(pin_force, float)


def axial_force(model: BoomModel, e: np.ndarray, multipliers: np.ndarray, phi: float,
                deformed: bool = False) -> np.ndarray:
    """N(x) = t(x) . F(x) at `gauss_points` (N): rigid tangent e_x(phi), or the deformed one of e."""
    F = beyond_force(model, -np.asarray(multipliers, float)[PIN_FORCE])
    if deformed:
        return np.einsum("kqi,kqi->kq", tangent_at(model, e), F)
    return F @ frame(phi)[:, 0]


def newton(model: BoomModel, phi: float, tol: float = 1e-14, max_iter: int = 25,
           passes: int = DEFAULT_PASSES) -> statics.StaticSolution:
    """Second-order statics: Newton on eq. 37 with K + K_sigma, N(x) from the linear solution
    (pass 1) and from the previous pass's solution after that (module doc)."""
    passes = check_passes(passes)
    t0 = time.perf_counter()
    solution = statics.newton(model, phi, tol, max_iter)
    iterations = solution.iterations
    for k in range(passes):
        N = axial_force(model, solution.e, solution.multipliers, phi, deformed=k > 0)
        solution = _newton_with(model, phi, model.stiffness + geometric_stiffness(model, N), tol, max_iter)
        iterations += solution.iterations
    return dataclasses.replace(solution, method="newton (second order)", iterations=iterations,
                               seconds=time.perf_counter() - t0)


def _newton_with(model: BoomModel, phi: float, stiffness, tol: float, max_iter: int) -> statics.StaticSolution:
    """ancf.statics.newton with another floating-frame stiffness (condensed and factorized here)."""
    t0 = time.perf_counter()
    statics._abs_stiffness(model)                    # the residual's scale: |K| of the linear model
    second = dataclasses.replace(model, stiffness=sp.csc_matrix(stiffness))
    st = statics._Statics(second, phi)
    c = split.condense(second.stiffness, second)
    local = cons.local_dofs(second)
    q = split.at_angle(c, st.R, st.e0[local], unrotate(st.Q, st.R), cons.pin_position(second, st.phi),
                       second.boom)
    zero7 = np.zeros(split.N_DEPENDENT)
    u_D, X, lam, f_X, it, _ = split.newton(q, zero7, np.zeros(4), np.zeros(cons.N_CONSTRAINTS), tol, max_iter)
    return st.solution(statics._full_displacement(st, c, q, u_D, X, f_X), lam, "newton (second order)",
                       it, t0, tol)


# --- Dynamics ----------------------------------------------------------------------------------

class DynamicSigma:
    """K_sigma(t) u = (g_x(phi) k_load + F_A2 . e_x(phi) k_pin) (x) I_3 u, two constant matrices."""

    def __init__(self, model: BoomModel):
        b = model.boom
        x = gauss_points(model)
        self.model = model
        self.k_load = scalar_geometric_stiffness(model, b.density * b.area * (b.length - x) + b.tip_mass)
        self.k_pin = scalar_geometric_stiffness(model, (x < b.pin_distance).astype(float))
        self.gravity = b.gravity

    def coefficients(self, phi: float, multipliers) -> tuple[float, float]:
        """(g_x, F_A2 . e_x): gravity's and the pin force's component along the rigid axis e_x(phi)."""
        e_x = frame(phi)[:, 0]
        return -self.gravity * e_x[1], float(-np.asarray(multipliers)[PIN_FORCE] @ e_x)

    def force(self, u: np.ndarray, phi: float, multipliers) -> np.ndarray:
        """K_sigma u for u in either frame (K_sigma commutes with P), same frame out."""
        c_load, c_pin = self.coefficients(phi, multipliers)
        U = u.reshape(-1, 3)
        return (c_load * (self.k_load @ U) + c_pin * (self.k_pin @ U)).reshape(u.shape)


class _Fixed:
    """A DynamicSigma whose force acts on a given displacement instead of the step's predictor."""

    def __init__(self, sigma: DynamicSigma, u_bar: np.ndarray):
        self.sigma, self.u_bar = sigma, u_bar

    def force(self, u, phi, multipliers):
        return self.sigma.force(self.u_bar, phi, multipliers)


def iterated_step(nm, state, profile, sigma: DynamicSigma, passes: int = 4, **options):
    """ancf.dynamics.newmark_step repeated with K_sigma u at the previous pass's u (floating frame):
    the fixed point solves (A + K_sigma) u = b exactly. Returns as newmark_step."""
    from . import dynamics
    new, iterations, residual = dynamics.newmark_step(nm, state, profile, sigma=sigma, **options)
    for _ in range(passes - 1):
        phi = profile(new.t)[0]
        R = frame(phi)
        u_bar = unrotate(new.e - rotate(nm.e0_bar, R), R)
        new, its, residual = dynamics.newmark_step(nm, state, profile, sigma=_Fixed(sigma, u_bar), **options)
        iterations += its
    return new, iterations, residual
