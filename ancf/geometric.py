"""Second-order ANCF-FFR: the geometric stiffness K_sigma of the axial force (not in the paper).

The paper's small strain (eqs. 14-16) cannot see that an axial force N(x) changes the bending
stiffness (P-delta). This module adds the consistent geometric stiffness of the element's own shape
functions, from the quadratic part of the Green-Lagrange axial strain under sigma_xx = N(x) / A
added to the strain energy (eqs. 19-20):

    K_sigma = int_V N(x) / A  S_,x^T S_,x  dV = k_sigma (x) I_3    (8 x 8 k_sigma per element),

symmetric, linear in N, and the same in the floating and the fixed frame (it commutes with P). N(x)
comes from the equilibrium of the part of the boom beyond x, N(x) = t(x) . F(x), with
F(x) = rho A g (L - x) + m g + [x < |A1A2|] F_A2 (F_A2 the pin force, -lambda of eqs. 34-36) and t
the rigid or the deformed tangent. Per element, 3 x 2 x 2 Gauss points integrate k_sigma exactly for
N linear in x. Statics: ancf.statics.second_order_newton (a fixed point on (u, N)); dynamics:
`DynamicSigma` (K_sigma u of the last step on the right side of the Newmark step).

The derivation, its assumptions and what it leaves out: docs/geometric_stiffness.md.
"""
from __future__ import annotations

import dataclasses
import math
from functools import lru_cache

import numpy as np

from . import band, compiled, element
from .assembly import BoomModel
from problem.boom import frame
from problem.section import Section

PIN_FORCE = slice(4, 7)     # lambda of eqs. 34-36: minus the pin force on A2's r


@lru_cache(maxsize=64)
def _section_products(l: float, section: Section):
    """Gauss points xi_q along x (3), G_q = w_q int_A s_,x s_,x^T dA / A (3 x 8 x 8), so that
    k_sigma = sum_q N(x_q) G_q (exact for N linear in x, module doc), and s_,x on the axis (3 x 8)."""
    xi, y, z, weight = element.gauss_element(3, 2, l, section)
    s_x = element.shape_functions(xi, y, z, l)[1]                   # (3 x section points, 8)
    G = np.einsum("q,qi,qj->qij", weight / section.area, s_x, s_x).reshape(3, -1, 8, 8).sum(axis=1)
    xi_x = xi.reshape(3, -1)[:, 0]
    axis = element.shape_functions(xi_x, 0.0, 0.0, l)[1]
    return xi_x, G, axis


@dataclasses.dataclass(frozen=True)
class _Rule:
    """The K_sigma rule of one (boom, N), stacked over the elements."""
    x: np.ndarray          # Gauss points along the axis (elements x 3), m from A1
    G: np.ndarray          # (elements, 3, 8, 8), see _section_products
    axis: np.ndarray       # s_,x on the axis (elements, 3, 8)
    nodes: np.ndarray      # the 8 scalar (4 per node) indices of each element (elements, 8)


_RULES: dict = {}


def _rule(model: BoomModel) -> _Rule:
    b = model.boom
    key = (b, model.n_nodes)
    if key not in _RULES:
        if len(_RULES) >= 64:
            _RULES.pop(next(iter(_RULES)))
        lengths = np.round(np.diff(model.x), 12)
        parts = [_section_products(l, b.cross_section) for l in lengths]
        _RULES[key] = _Rule(x=model.x[:-1, None] + np.array([p[0] for p in parts]) * lengths[:, None],
                            G=np.array([p[1] for p in parts]), axis=np.array([p[2] for p in parts]),
                            nodes=4 * np.arange(lengths.size)[:, None] + np.arange(8))
    return _RULES[key]


def gauss_points(model: BoomModel) -> np.ndarray:
    """Axial positions x (m, from A1) of the K_sigma rule, shape (elements, 3)."""
    return _rule(model).x


def _check_N(model: BoomModel, N) -> np.ndarray:
    N = np.asarray(N, float)
    shape = _rule(model).x.shape
    if N.shape != shape:
        raise ValueError(f"N must be given at the {shape[0]} x 3 Gauss points of gauss_points(model), "
                         f"got shape {N.shape}")
    return N


def element_matrices(model: BoomModel, N: np.ndarray) -> np.ndarray:
    """k_sigma of every element (elements x 8 x 8) for the axial force N at `gauss_points`."""
    G = _rule(model).G
    return np.matmul(_check_N(model, N)[:, None, :], G.reshape(G.shape[0], 3, 64)).reshape(-1, 8, 8)


def scalar_geometric_stiffness(model: BoomModel, N: np.ndarray) -> band.Band:
    """k_sigma (4N x 4N, banded; K_sigma = k_sigma (x) I_3) for the axial force N at `gauss_points` (N)."""
    return band.from_blocks(element_matrices(model, N), model.n_nodes, 4)


def geometric_stiffness(model: BoomModel, N: np.ndarray):
    """K_sigma = k_sigma (x) I_3 (12N x 12N) as a scipy matrix (csc), the same in every frame (module doc)."""
    return scalar_geometric_stiffness(model, N).kron_identity(3).tocsc()


def sigma_force(model: BoomModel, N: np.ndarray, u: np.ndarray) -> np.ndarray:
    """K_sigma u without assembling K_sigma (element by element, vectorized); u in either frame."""
    k = element_matrices(model, N)
    nodes = _rule(model).nodes
    U = u.reshape(-1, 3)
    fe = np.matmul(k, U[nodes])
    f = np.zeros_like(U)
    f[nodes[:, :4]] += fe[:, :4]        # node A of each element: no index twice within one half
    f[nodes[:, 4:]] += fe[:, 4:]        # node B
    return f.reshape(u.shape)


def tangent_at(model: BoomModel, e: np.ndarray) -> np.ndarray:
    """Unit tangents r_x / |r_x| of the neutral axis at `gauss_points`, shape (elements, 3, 3)."""
    rule = _rule(model)
    r_x = np.einsum("kqi,kic->kqc", rule.axis, e.reshape(-1, 3)[rule.nodes])
    return r_x / np.linalg.norm(r_x, axis=2, keepdims=True)


def _beyond(model: BoomModel) -> tuple[np.ndarray, np.ndarray]:
    """At `gauss_points`: the mass of the part [x, L] (kg, the tip mass included) and 1 inboard of A2."""
    b = model.boom
    x = gauss_points(model)
    return b.density * b.area * (b.length - x) + b.tip_mass, (x < b.pin_distance).astype(float)


def beyond_force(model: BoomModel, pin_force: np.ndarray) -> np.ndarray:
    """F(x) at `gauss_points`: the external force on the part [x, L] (fixed frame), shape (elements, 3, 3)."""
    mass, inboard = _beyond(model)
    g = np.array([0.0, -model.boom.gravity, 0.0])
    return mass[..., None] * g + inboard[..., None] * np.asarray(pin_force, float)


def axial_force(model: BoomModel, e: np.ndarray, multipliers: np.ndarray, phi: float,
                deformed: bool = False) -> np.ndarray:
    """N(x) = t(x) . F(x) at `gauss_points` (N): rigid tangent e_x(phi), or the deformed one of e."""
    F = beyond_force(model, -np.asarray(multipliers, float)[PIN_FORCE])
    if deformed:
        return np.einsum("kqi,kqi->kq", tangent_at(model, e), F)
    return F @ frame(phi)[:, 0]


class DynamicSigma:
    """K_sigma(t) u = (g_x(phi) k_load + F_A2 . e_x(phi) k_pin) (x) I_3 u, two constant matrices."""

    def __init__(self, model: BoomModel):
        mass, inboard = _beyond(model)
        self.model = model
        self.k_load = scalar_geometric_stiffness(model, mass)
        self.k_pin = scalar_geometric_stiffness(model, inboard)
        self.gravity = model.boom.gravity

    def coefficients(self, phi: float, multipliers) -> tuple[float, float]:
        """(g_x, F_A2 . e_x): gravity's and the pin force's component along the rigid axis e_x(phi), as the
        compiled Newmark loop takes them (ancf/newmark_loop.c, sigma_coefficients)."""
        lam, out = np.ascontiguousarray(multipliers, dtype=float), np.empty(2)
        compiled.library().sigma_coefficients(self.gravity, math.cos(phi), math.sin(phi), lam.ctypes.data,
                                              out.ctypes.data)
        return float(out[0]), float(out[1])

    def force(self, u: np.ndarray, phi: float, multipliers) -> np.ndarray:
        """K_sigma u for u in either frame (K_sigma commutes with P), same frame out."""
        c_load, c_pin = self.coefficients(phi, multipliers)
        U = u.reshape(-1, 3)
        return (c_load * (self.k_load @ U) + c_pin * (self.k_pin @ U)).reshape(u.shape)
