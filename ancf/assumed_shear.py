"""A second element formulation, "assumed-shear": the paper's coordinates, mass and loads, a
stiffness that does not lock (not the paper's; the combination is ours).

Same 12 coordinates per node, same shape functions (eqs. 3-9) and r = S e (eq. 10), same constant
mass matrix (eq. 12), gravity (eq. 25), moment (eq. 29) and constraints (eqs. 30-36): only K of
eq. 21 changes, so every solver of the paper's element runs on it unchanged. Per bending plane (x-y;
x-z alike), with a the displacement of r_y and u0 the centre line's:

    gamma~(x) = (1 - xi) (a_x + u0_y')_A + xi (a_x + u0_y')_B       (shear tied at the nodes, MITC-like)
    kappa = u0_y'' - gamma~',   eps_xx = u0_x' - y kappa_z - z kappa_y   (the section rotation's curvature)

with the shear energy int kGA gamma~^2 (G = E / (2 (1 + nu)), k Cowper's of the section,
problem/section.py); everything else keeps
eq. 18 with mu = 0. 3 x 2 x 2 Gauss points integrate B^T Q B exactly. It tends to Timoshenko's beam
(reference/beam_theory.py), at first order in the element length because of the force jump at A2.

Why the paper's element locks, the derivation, its sources and properties: docs/assumed_shear.md.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .element import N_ELEM, gauss_element, read_only, shape_functions
from problem.section import Section

NAME = "assumed-shear"
SECTION_TERMS = (2, 3, 6, 7)      # s_x's terms in y and z (of r_y, r_z); the others are the centre line's
R_X = (1, 5)                      # r_xA, r_xB among s_1..s_8


def strain_matrix(xi, y, z, l):
    """B with eps = B (e - e0) at the points, shape (n_points, 8, 24), rows [eps_xx, eps_yy, eps_zz,
    gamma_xy (its terms in y, z), gamma_yz, gamma_xz (its terms in y, z), gamma~_xy, gamma~_xz]: the
    strain of eqs. 14-16 with the centre line's transverse shear replaced by the assumed gamma~ (its
    own rows, for its own modulus) and the bending by kappa (module doc; docs/assumed_shear.md)."""
    xi, y, z = np.broadcast_arrays(np.asarray(xi, float), np.asarray(y, float), np.asarray(z, float))
    xi, y, z = xi.ravel(), y.ravel(), z.ravel()
    _, s_x, s_y, s_z = shape_functions(xi, y, z, l)
    n = xi.size
    section = np.zeros_like(s_x)
    section[:, SECTION_TERMS] = s_x[:, SECTION_TERMS]
    s_xx = np.zeros((n, 8))                         # u0'' of the cubic Hermite centre line
    s_xx[:, 0], s_xx[:, 1] = (-6 + 12 * xi) / l ** 2, (-4 + 6 * xi) / l
    s_xx[:, 4], s_xx[:, 5] = (6 - 12 * xi) / l ** 2, (6 * xi - 2) / l
    tied = np.zeros((n, 8))                         # u0' tied at the nodes: (1 - xi) r_xA + xi r_xB
    tied[:, R_X[0]], tied[:, R_X[1]] = 1 - xi, xi
    tied_x = np.zeros((n, 8))                       # its derivative
    tied_x[:, R_X[0]], tied_x[:, R_X[1]] = -1 / l, 1 / l
    B = np.zeros((n, 8, 8, 3))
    B[:, 0, :, 0] = s_x                             # u0_x' + y a_x' + z b_x', of which
    B[:, 0, :, 1] = y[:, None] * (tied_x - s_xx)    # y (gamma~_xy' - u0_y''): with a_x', -y kappa_z
    B[:, 0, :, 2] = z[:, None] * (tied_x - s_xx)    # z (gamma~_xz' - u0_z'')
    B[:, 1, :, 1] = s_y                             # eps_yy
    B[:, 2, :, 2] = s_z                             # eps_zz
    B[:, 3, :, 1] = section                         # gamma_xy: y a_y' + z b_y'
    B[:, 4, :, 1], B[:, 4, :, 2] = s_z, s_y         # gamma_yz
    B[:, 5, :, 2] = section                         # gamma_xz: y a_z' + z b_z'
    B[:, 6, :, 0], B[:, 6, :, 1] = s_y, tied        # gamma~_xy = a_x + u0_y' tied
    B[:, 7, :, 0], B[:, 7, :, 2] = s_z, tied        # gamma~_xz = b_x + u0_z' tied
    return B.reshape(n, 8, N_ELEM)


def elasticity_matrix(E: float, nu: float, section: Section) -> np.ndarray:
    """eq. 18 with mu = 0 on the first six rows of strain_matrix, k G on the assumed shear (k of the section)."""
    kG = section.shear_coefficient(nu) * E / (2.0 * (1.0 + nu))
    return np.diag([E, E, E, E / 2, E / 2, E / 2, kG, kG])


@lru_cache(maxsize=64)
def stiffness_matrix(l, section: Section, E, nu):
    """Element stiffness matrix, 24 x 24, in the floating frame (in eq. 21's place: int B^T Q B dV)."""
    xi, y, z, weight = gauss_element(3, 2, l, section)
    B = strain_matrix(xi, y, z, l)
    K = np.einsum("q,qai,ab,qbj->ij", weight, B, elasticity_matrix(E, nu, section), B)
    return read_only(0.5 * (K + K.T))
