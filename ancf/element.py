"""The fully parametrized 3D ANCF beam element (Han et al. 2018, eqs. 1-25).

A node carries 12 coordinates (eq. 1): the position r and the gradients r_x, r_y, r_z. An element
of length l joins nodes A and B; its 24 coordinates are ordered [r_A, r_xA, r_yA, r_zA, r_B, r_xB,
r_yB, r_zB]. The position of the material point (x, y, z), x in [0, l] along the axis and (y, z) in
the section, is r = S e (eq. 10) with S = [s_1 I, ..., s_8 I] (eqs. 3-9): cubic Hermite along x,
linear in y and z.

All matrices are computed in the floating (rigid boom) frame, where the reference configuration is
straight, from Gauss rules that are exact for their polynomial integrands (see each function). The
section is a problem.section.Section: the paper's solid rectangle h x w, or a hollow box, integrated
rectangle by rectangle over its walls (not in the paper, which has the rectangle only).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from problem.section import Section

N_NODE = 12      # coordinates per node
N_ELEM = 24      # coordinates per element


def shape_functions(xi, y, z, l):
    """s_1..s_8 of eqs. 3-9 at xi = x / l, and their derivatives by x, y, z (each shape (..., 8))."""
    xi, y, z = np.broadcast_arrays(np.asarray(xi, float), np.asarray(y, float), np.asarray(z, float))
    zero = np.zeros_like(xi)
    s = np.stack([1 - 3 * xi**2 + 2 * xi**3,
                  l * (xi - 2 * xi**2 + xi**3),
                  y * (1 - xi),
                  z * (1 - xi),
                  3 * xi**2 - 2 * xi**3,
                  l * (xi**3 - xi**2),
                  y * xi,
                  z * xi], axis=-1)
    s_x = np.stack([(-6 * xi + 6 * xi**2) / l,
                    1 - 4 * xi + 3 * xi**2,
                    -y / l,
                    -z / l,
                    (6 * xi - 6 * xi**2) / l,
                    3 * xi**2 - 2 * xi,
                    y / l,
                    z / l], axis=-1)
    s_y = np.stack([zero, zero, 1 - xi, zero, zero, zero, xi, zero], axis=-1)
    s_z = np.stack([zero, zero, zero, 1 - xi, zero, zero, zero, xi], axis=-1)
    return s, s_x, s_y, s_z


def read_only(a):
    """`a`, made immutable in place and returned: the element matrices are cached (lru_cache) and
    shared by every model with the same element dimensions and material, so no caller may write into them."""
    a.setflags(write=False)
    return a


@lru_cache(maxsize=None)
def _legendre(n):
    """numpy's Gauss-Legendre points and weights on [-1, 1], computed once per n (read-only)."""
    return tuple(read_only(a) for a in np.polynomial.legendre.leggauss(n))


def gauss_element(n_x, n_yz, l, section: Section):
    """The Gauss-Legendre rule on an element's volume [0, l] x section: n_x points along x (exact to
    degree 2 n_x - 1) times, on each rectangle of section.rectangles(), n_yz in y and in z (exact to
    degree 2 n_yz - 1 in each). Returns the points as (xi = x / l, y, z) and their weights (summing to
    l A), each flattened to n_x * (n_yz^2 per rectangle) entries, ordered by x first."""
    gx, wx = _legendre(n_x)
    gy, wy = _legendre(n_yz)
    parts = []
    for y0, y1, z0, z1 in section.rectangles():
        xi, y, z = np.meshgrid((gx + 1) / 2, (y0 + y1) / 2 + gy * (y1 - y0) / 2, (z0 + z1) / 2 + gy * (z1 - z0) / 2,
                               indexing="ij")
        weight = np.einsum("i,j,k->ijk", wx * l / 2, wy * (y1 - y0) / 2, wy * (z1 - z0) / 2)
        parts.append([a.reshape(n_x, -1) for a in (xi, y, z, weight)])
    return tuple(np.concatenate(a, axis=1).ravel() for a in zip(*parts))


@lru_cache(maxsize=64)
def scalar_mass(l, section: Section, rho):
    """The 8 x 8 matrix m with M_e = m (x) I_3 (eq. 12: M = int rho S^T S dV).

    s_i s_j is of degree 6 in x and 2 in y, z: 4 Gauss points along x (exact to degree 7) and 2 in
    y and z (exact to degree 3) integrate it exactly.
    """
    xi, y, z, weight = gauss_element(4, 2, l, section)
    s = shape_functions(xi, y, z, l)[0]
    return read_only(rho * np.einsum("q,qi,qj->ij", weight, s, s))


def mass_matrix(l, section: Section, rho):
    """Element mass matrix, 24 x 24 (eq. 12), constant and the same in every frame."""
    return np.kron(scalar_mass(l, section, rho), np.eye(3))


@lru_cache(maxsize=64)
def scalar_weight(l, section: Section, rho):
    """The 8-vector q with the gravity force Q_g = q (x) g (eq. 25: Q_g = int rho S^T g dV).

    s_i is cubic in x and linear in y, z: the mass rule (4 x 2 x 2) is exact.
    """
    xi, y, z, weight = gauss_element(4, 2, l, section)
    s = shape_functions(xi, y, z, l)[0]
    return read_only(rho * weight @ s)


def strain_matrix(xi, y, z, l):
    """B with eps = B (e - e0) at the given points, shape (n_points, 6, 24) (eqs. 14-16).

    eps = [eps_xx, eps_yy, eps_zz, gamma_xy, gamma_yz, gamma_xz] is the small (Cauchy) strain of the
    displacement u = S (e - e0) measured in the floating frame.
    """
    _, s_x, s_y, s_z = shape_functions(xi, y, z, l)
    n = s_x.shape[0]
    B = np.zeros((n, 6, 8, 3))
    B[:, 0, :, 0] = s_x                       # du_x/dx
    B[:, 1, :, 1] = s_y                       # du_y/dy
    B[:, 2, :, 2] = s_z                       # du_z/dz
    B[:, 3, :, 0], B[:, 3, :, 1] = s_y, s_x   # du_x/dy + du_y/dx
    B[:, 4, :, 1], B[:, 4, :, 2] = s_z, s_y   # du_y/dz + du_z/dy
    B[:, 5, :, 0], B[:, 5, :, 2] = s_z, s_x   # du_x/dz + du_z/dx
    return B.reshape(n, 6, N_ELEM)


def elasticity_matrix(E):
    """Q of eq. 18 with mu = 0: diag(E, E, E, E/2, E/2, E/2) (no Poisson coupling, against locking)."""
    return np.diag([E, E, E, E / 2, E / 2, E / 2])


@lru_cache(maxsize=64)
def stiffness_matrix(l, section: Section, E):
    """Element stiffness matrix, 24 x 24, in the floating frame (eq. 21: K = int B^T Q B dV).

    Entries of B are at most quadratic in x and linear in y, z, so B^T Q B is of degree 4 in x and 2
    in y, z: 3 Gauss points along x (exact to degree 5) and 2 in y and z integrate it exactly.
    """
    xi, y, z, weight = gauss_element(3, 2, l, section)
    B = strain_matrix(xi, y, z, l)
    K = np.einsum("q,qai,ab,qbj->ij", weight, B, elasticity_matrix(E), B)
    return read_only(0.5 * (K + K.T))


def reference_coordinates(x_a, x_b, offset=(0.0, 0.0, 0.0)):
    """e0 of a straight element along the frame's x axis from x_a to x_b (eq. 1 at the rigid state)."""
    offset = np.asarray(offset, float)
    node = lambda x: np.concatenate([offset + [x, 0.0, 0.0], np.eye(3).ravel()])
    return np.concatenate([node(x_a), node(x_b)])
