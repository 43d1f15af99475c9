"""The ANCF element (eqs. 1-25): mass, rigid-body motions, stiffness spectrum, pure bending."""
import numpy as np
import pytest

from ancf import element
from ancf.assembly import line_matrices
from problem.boom import Boom
from problem.section import Section

L_E, H, W, RHO, E = 0.7, 0.1, 0.08, 7850.0, 2.1e11
SECTION = Section(H, W)

# Scalar coordinate vectors (per node: r, r_x, r_y, r_z) of simple fields f(x, y, z):
ONE = np.array([1, 0, 0, 0, 1, 0, 0, 0.0])             # f = 1
X = np.array([0, 1, 0, 0, L_E, 1, 0, 0.0])             # f = x
Y = np.array([0, 0, 1, 0, 0, 0, 1, 0.0])               # f = y
Z = np.array([0, 0, 0, 1, 0, 0, 0, 1.0])               # f = z


def test_shape_functions_reproduce_their_fields():
    xi, y, z = np.random.default_rng(0).uniform(-0.5, 1, (3, 20))
    s = element.shape_functions(xi, y, z, L_E)[0]
    np.testing.assert_allclose(s @ ONE, 1.0, atol=1e-14)
    np.testing.assert_allclose(s @ X, xi * L_E, atol=1e-14)
    np.testing.assert_allclose(s @ Y, y, atol=1e-14)
    np.testing.assert_allclose(s @ Z, z, atol=1e-14)


def test_mass_and_first_and_second_moments():
    # Exact integrals of rho over the box [0, l] x [-h/2, h/2] x [-w/2, w/2].
    m = element.scalar_mass(L_E, SECTION, RHO)
    A = H * W
    assert ONE @ m @ ONE == pytest.approx(RHO * A * L_E, rel=1e-13)           # total mass
    assert ONE @ m @ X == pytest.approx(RHO * A * L_E**2 / 2, rel=1e-13)      # centroid at l/2
    assert abs(ONE @ m @ Y) < 1e-12 and abs(ONE @ m @ Z) < 1e-12              # centroid on the axis
    assert X @ m @ X == pytest.approx(RHO * A * L_E**3 / 3, rel=1e-13)
    assert Y @ m @ Y == pytest.approx(RHO * L_E * W * H**3 / 12, rel=1e-13)   # rho l I_z
    q = element.scalar_weight(L_E, SECTION, RHO)
    assert q @ ONE == pytest.approx(RHO * A * L_E, rel=1e-13)
    M = element.mass_matrix(L_E, SECTION, RHO)
    assert np.allclose(M, M.T) and np.linalg.eigvalsh(M).min() > 0


def _rigid_modes():
    """Three translations and three infinitesimal rotations of the reference element."""
    e0 = element.reference_coordinates(0.0, L_E)
    modes = []
    for k in range(3):
        t = np.zeros(3)
        t[k] = 1.0
        modes.append(np.concatenate([np.concatenate([t, np.zeros(9)])] * 2))
    for k in range(3):
        w = np.zeros(3)
        w[k] = 1.0
        # d(vector) = w x vector, for the position and every gradient of both nodes
        modes.append(np.concatenate([np.cross(w, v) for v in e0.reshape(8, 3)]))
    return np.array(modes).T


def test_rigid_body_motions_give_no_elastic_force():
    K = element.stiffness_matrix(L_E, SECTION, E)
    modes = _rigid_modes()
    assert np.linalg.matrix_rank(modes) == 6
    assert np.abs(K @ modes).max() < 1e-12 * np.abs(K).max()


def test_stiffness_symmetric_semidefinite_with_six_zero_eigenvalues():
    K = element.stiffness_matrix(L_E, SECTION, E)
    assert np.array_equal(K, K.T)
    ev = np.linalg.eigvalsh(K) / np.abs(K).max()
    assert ev.min() > -1e-12
    assert np.sum(ev < 1e-10) == 6 and ev[6] > 1e-6


def _clamped_cantilever(boom, n_elements, tip_force=(0, 0, 0), tip_r_y_force=(0, 0, 0), weight=False):
    """Tip deflection (local y) of a cantilever clamped at x = 0 (all 12 coordinates of node 0)."""
    x = np.linspace(0.0, boom.length, n_elements + 1)
    _, K, q = line_matrices(boom, x)
    F = np.kron(q, [0, -boom.gravity, 0]) if weight else np.zeros(K.shape[0])
    F[-12:-9] += tip_force
    F[-6:-3] += tip_r_y_force
    free = np.arange(12, K.shape[0])
    u = np.linalg.solve(K.toarray()[np.ix_(free, free)], F[free])
    return u[-11], u[-6]          # tip v and the x component of the tip's r_y change


def test_pure_bending_is_exact_with_one_element():
    # End moment M about +z on a cantilever: v(L) = M L^2 / (2 E I) (Euler-Bernoulli, exact for
    # constant curvature). The moment's virtual work M dtheta with theta = -r_y,x gives the force -M
    # on the x component of the tip's r_y.
    boom = Boom(length=2.0, pin_distance=1.0)
    M = 500.0
    v, ry_x = _clamped_cantilever(boom, 1, tip_r_y_force=(-M, 0, 0))
    EI = boom.youngs_modulus * boom.second_moment
    assert v == pytest.approx(M * boom.length**2 / (2 * EI), rel=1e-10)
    assert -ry_x == pytest.approx(M * boom.length / EI, rel=1e-10)
