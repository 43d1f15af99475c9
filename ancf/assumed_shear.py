"""A second element formulation, "assumed-shear": the paper's coordinates, mass and loads, a
stiffness that does not lock (not the paper's; the combination below is ours).

Same 12 coordinates per node, same shape functions (eqs. 3-10), same constant mass matrix (eq. 12),
gravity (eq. 25), moment (eq. 29) and constraints (eqs. 30-36): only K of eq. 21 changes, so every
solver of the paper's element (Newton, the split iteration, the partitioned Newton, the second-order
model, Newmark) runs on it unchanged.

Why the paper's element is blunt. In the floating frame the displacement is u = u0(x) + y a(x) + z b(x)
with u0 the centre line's (cubic Hermite in r, r_x) and a, b the displacements of r_y, r_z (linear
between the nodes). In the luffing plane the section turns by theta = -a_x, and eq. 21 takes its
bending from eps_xx = ... + y a_x' (theta' constant along an element: a constant curvature) and its
shear from gamma_xy = a_x + u0_y' (u0_y' quadratic against theta linear). It behaves like a linear
Timoshenko element: its bending converges at second order from far off (27 % at N = 4 on the paper's
boom), and the nodal slopes r_x only follow the section rotation through the shear penalty.

What this element does instead, per bending plane (here x-y; x-z alike with b_x, u0_z):

* The transverse shear strain is assumed, linear between its values at the nodes,

      gamma~(x) = (1 - xi) (a_x + u0_y')_A + xi (a_x + u0_y')_B                    (tying at the nodes)

  an assumed natural strain with its tying points at the element ends (the idea of the MITC elements:
  Bathe, Finite Element Procedures, 2nd ed. 2014, sec. 5.4; Bathe and Dvorkin, Int. J. Numer. Meth.
  Engng 21, 1985, 367-383). It leaves out the quadratic bubble of u0_y' that the paper's gamma_xy
  penalizes; that bubble is the linear part of the centre line's curvature, which the bending below
  carries: what is removed from the shear energy is carried by another term, and no mode is lost.
* The curvature is that of the section rotation rebuilt from the centre line and the assumed shear,
  theta~ = u0_y' - gamma~ (theta = w' - gamma of Timoshenko's beam, with w' the centre line's slope):

      kappa = theta~' = u0_y'' - gamma~' ,  eps_xx = u0_x' - y kappa_z - z kappa_y     (in eq. 21's place)

  On an element kappa = -(a_x' + mean(u0_y'') - u0_y''): the paper's constant curvature plus the
  linear variation of the centre line's. Bending from the centre line's curvature as in the
  structural ANCF beams (Nachbagauer, Gruber, Gerstmayr, J. Comput. Nonlinear Dynam. 8, 2013,
  021004), but through the section rotation: where M_B (eq. 29) acts on A2's r_y and the arm (eq. 30)
  holds A1's r_y, a change of r_y alone changes gamma~ at its node and with it kappa on both elements
  beside it, a tie of stiffness EI / l that grows as elements shrink. A tie through the shear term
  alone (bending from u0_y'' only) would have the stiffness kGA l and grow soft.
* Shear modulus: the transverse shear energy is int kGA gamma~^2 with G = E / (2 (1 + nu)), nu the
  boom's Poisson ratio, and k Cowper's coefficient of the rectangle (problem.boom.cowper_shear_
  coefficient): the element tends to Timoshenko's beam of reference/beam_theory.py. Everything else
  keeps eq. 18 with mu = 0: eps_yy, eps_zz, gamma_yz of the section and the parts of gamma_xy, gamma_xz
  linear in y and z (torsion, the section's stretch along x) with diag(E, E, E, E/2, E/2, E/2).

Properties (tests/test_assumed_shear.py): 6 zero-energy modes of a free element, the rigid motions,
for L/h from 2 to 300; an element reproduces pure tension and pure bending exactly (with zero shear it
is the cubic Hermite Euler-Bernoulli element, exact at the nodes); the constrained boom has none.
What it cannot do in these coordinates: r_x is one vector at a node, so the axial and the shear strain
are continuous at every node, and at A2, where the pin's reaction makes the axial and the shear force
jump, the jump is spread over the elements beside it: the element converges to Timoshenko's beam at
first order in the element length, from a small start (the report's figures).

Integration: entries of B are at most quadratic in x and linear in y, z, as in eq. 21: 3 Gauss points
along x and 2 in y and z integrate B^T Q B exactly.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .element import N_ELEM, _gauss_box, _read_only, shape_functions
from problem.boom import cowper_shear_coefficient

NAME = "assumed-shear"
SECTION_TERMS = (2, 3, 6, 7)      # s_x's terms in y and z (of r_y, r_z); the others are the centre line's
R_X = (1, 5)                      # r_xA, r_xB among s_1..s_8


def strain_matrix(xi, y, z, l):
    """B with eps = B (e - e0) at the points, shape (n_points, 8, 24), rows [eps_xx, eps_yy, eps_zz,
    gamma_xy (its terms in y, z), gamma_yz, gamma_xz (its terms in y, z), gamma~_xy, gamma~_xz]: the
    strain of eqs. 14-16 with the centre line's transverse shear replaced by the assumed gamma~ (its
    own rows, for its own modulus) and the bending by kappa (module doc)."""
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


def elasticity_matrix(E: float, nu: float) -> np.ndarray:
    """eq. 18 with mu = 0 on the first six rows of strain_matrix, k G on the assumed shear."""
    kG = cowper_shear_coefficient(nu) * E / (2.0 * (1.0 + nu))
    return np.diag([E, E, E, E / 2, E / 2, E / 2, kG, kG])


@lru_cache(maxsize=64)
def stiffness_matrix(l, h, w, E, nu):
    """Element stiffness matrix, 24 x 24, in the floating frame (in eq. 21's place: int B^T Q B dV)."""
    xi, y, z, weight = _gauss_box(3, 2, l, h, w)
    B = strain_matrix(xi, y, z, l)
    K = np.einsum("q,qai,ab,qbj->ij", weight, B, elasticity_matrix(E, nu), B)
    return _read_only(0.5 * (K + K.T))
