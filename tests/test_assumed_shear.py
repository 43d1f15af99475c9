"""The assumed-shear element (ancf/assumed_shear.py): its modes, patch tests, convergence to
Timoshenko's beam, and that every solver of the paper's element runs on it."""
import math

import numpy as np
import pytest

from ancf import assumed_shear, element, statics
from ancf.modes import constraint_null_basis
from ancf.assembly import ELEMENTS, assemble, check_element
from problem.boom import PAPER, ProblemError
from problem.section import Section
from reference import beam_theory
from tests.test_element import _rigid_modes

L_E, E, NU = 0.7, 2.1e11, 0.3
NEW = assumed_shear.NAME


def _stiffness(l, h, w):
    return assumed_shear.stiffness_matrix(l, Section(h, w), E, NU)


@pytest.mark.parametrize("slenderness", [2, 10, 60, 300])
def test_a_free_element_has_exactly_the_six_rigid_motions_as_zero_energy_modes(slenderness):
    h = L_E / slenderness
    K = _stiffness(L_E, h, 0.8 * h)
    modes = _rigid_modes()
    scale = np.abs(K).max()
    # the rigid motions (tests/test_element.py) give no elastic force ...
    assert np.abs(K @ modes).max() < 1e-12 * scale * L_E
    # ... and nothing else does: the 7th eigenvalue stands far above round-off of the largest
    ev = np.linalg.eigvalsh(K)
    assert np.all(np.abs(ev[:6]) < 1e-12 * ev[-1])
    assert ev[6] > 1e4 * 1e-16 * ev[-1] * 24 and ev[6] > 1e6 * np.abs(ev[:6]).max()


@pytest.mark.parametrize("name", list(ELEMENTS))
@pytest.mark.parametrize("n_nodes", [4, 10])
def test_the_constrained_boom_has_no_zero_energy_mode(name, n_nodes):
    model = assemble(PAPER, n_nodes, name)
    T = constraint_null_basis(model).toarray()
    K = T.T @ model.stiffness_global(0.0).toarray() @ T
    ev = np.linalg.eigvalsh(0.5 * (K + K.T))
    # the smallest: the first bending mode's stiffness, of order EI / L^3 against the largest's E A / l
    boom = PAPER
    assert ev[0] > 0.1 * boom.youngs_modulus * boom.second_moment / boom.length ** 3


def _patch(field):
    """Nodal displacements (24) of u(x, y, z) = u0(x) + y a(x) + z b(x) given as
    field(x) -> (u0, u0', a, b) at the ends of one element [0, L_E]."""
    out = []
    for x in (0.0, L_E):
        u0, du0, a, b = (np.asarray(v, float) for v in field(x))
        out += [u0, du0, a, b]
    return np.concatenate(out)


@pytest.mark.parametrize("stiffness", [lambda l, h, w: element.stiffness_matrix(l, Section(h, w), E), _stiffness],
                         ids=["paper", NEW])
def test_patch_tests_pure_tension_and_pure_bending_are_exact(stiffness):
    h, w = 0.1, 0.08
    A, I_z, I_y = h * w, w * h ** 3 / 12, h * w ** 3 / 12
    K = stiffness(L_E, h, w)
    eps, kappa = 1e-4, 1e-3
    # pure tension (mu = 0 in both: no lateral contraction): u = eps x e_x; end forces -+ E A eps
    f = K @ _patch(lambda x: ([eps * x, 0, 0], [eps, 0, 0], [0, 0, 0], [0, 0, 0]))
    expected = np.zeros(24)
    expected[0], expected[12] = -E * A * eps, E * A * eps
    np.testing.assert_allclose(f, expected, atol=1e-9 * E * A * eps)
    # pure bending in the luffing plane: v = kappa x^2 / 2, the section turned by kappa x (r_y's x
    # displacement -kappa x): couples -+ E I kappa on r_y's x coordinate at the ends, no shear
    f = K @ _patch(lambda x: ([0, kappa * x * x / 2, 0], [0, kappa * x, 0], [-kappa * x, 0, 0], [0, 0, 0]))
    expected = np.zeros(24)
    expected[6], expected[18] = E * I_z * kappa, -E * I_z * kappa
    np.testing.assert_allclose(f, expected, atol=1e-9 * E * I_z * kappa / h)
    # and out of the plane: w = kappa x^2 / 2, r_z's x displacement -kappa x
    f = K @ _patch(lambda x: ([0, 0, kappa * x * x / 2], [0, 0, kappa * x], [0, 0, 0], [-kappa * x, 0, 0]))
    expected = np.zeros(24)
    expected[9], expected[21] = E * I_y * kappa, -E * I_y * kappa
    np.testing.assert_allclose(f, expected, atol=1e-9 * E * I_y * kappa / w)


def test_it_is_the_cubic_hermite_euler_bernoulli_element_when_shear_is_stiff():
    # With the shear tie at the nodes (gamma~ = 0), the bending energy of the centre line is that of
    # the Hermite beam element, E I int v''^2: check it on a v with v'' linear (a cubic).
    h, w = 0.1, 0.08
    K = _stiffness(L_E, h, w)
    c2, c3 = 2e-3, 5e-3
    v = lambda x: c2 * x ** 2 + c3 * x ** 3
    dv = lambda x: 2 * c2 * x + 3 * c3 * x ** 2
    u = _patch(lambda x: ([0, v(x), 0], [0, dv(x), 0], [-dv(x), 0, 0], [0, 0, 0]))
    I_z = w * h ** 3 / 12
    exact = 0.5 * E * I_z * (4 * c2 ** 2 * L_E + 12 * c2 * c3 * L_E ** 2 + 12 * c3 ** 2 * L_E ** 3)
    assert 0.5 * u @ K @ u == pytest.approx(exact, rel=1e-12)


def _timoshenko(boom, phi):
    """The closed-form Timoshenko beam (reference/beam_theory.py) with this element's k and G."""
    return beam_theory.tip_deflection(boom, phi, "timoshenko", nu=boom.poisson_ratio,
                                      shear_coefficient=boom.cross_section.shear_coefficient(boom.poisson_ratio))


def _discretization_errors(name, boom, phi, node_counts, limit):
    return [abs(statics.static_newton(assemble(boom, n, name), phi).tip_deflection - limit) / abs(limit)
            for n in node_counts]


@pytest.mark.parametrize("angle_deg, tip_mass", [(0.0, 0.0), (60.0, 50.0)])
def test_it_converges_to_timoshenkos_beam_at_first_order(angle_deg, tip_mass):
    """Against the closed-form Timoshenko beam it discretizes (nu = 0.3, Cowper's k): the error falls
    with N over the paper's N = 4..28 at a fitted order near 1 (the jump of the axial and shear force
    at A2, docs/assumed_shear.md), and N = 400 is within 1e-5 of it."""
    boom, phi = PAPER.with_(tip_mass=tip_mass), math.radians(angle_deg)
    limit = _timoshenko(boom, phi)
    nodes = [4, 10, 16, 22, 28]
    errors = _discretization_errors(NEW, boom, phi, nodes, limit)
    assert all(b < a for a, b in zip(errors, errors[1:]))
    order = -np.polyfit(np.log(nodes), np.log(errors), 1)[0]
    print(f"\n{NEW}: |w_N - w_Timoshenko| / |w| = " + ", ".join(f"{e:.2e}" for e in errors)
          + f" at N = {nodes}; fitted order {order:.2f}")
    assert 0.9 < order < 1.3
    assert errors[0] < 1e-3
    assert _discretization_errors(NEW, boom, phi, [400], limit)[0] < 1e-5


def test_the_paper_element_converges_at_second_order_to_its_own_beam():
    """The paper's element against the Timoshenko beam of its own eq. 18 (nu = 0, k = 1): order near 2."""
    boom, phi = PAPER, 0.0
    limit = beam_theory.tip_deflection(boom, phi, "timoshenko", nu=0.0, shear_coefficient=1.0)
    nodes = [4, 10, 16, 22, 28]
    errors = _discretization_errors("paper", boom, phi, nodes, limit)
    order = -np.polyfit(np.log(nodes), np.log(errors), 1)[0]
    print(f"\npaper: errors {', '.join(f'{e:.2e}' for e in errors)}; fitted order {order:.2f}")
    assert all(b < a for a, b in zip(errors, errors[1:])) and order > 1.7


@pytest.mark.parametrize("method", ["split", "partitioned", "second_order"])
def test_every_static_solver_runs_on_it(method):
    model, phi = assemble(PAPER.with_(tip_mass=50.0), 10, NEW), math.radians(30.0)
    w = statics.static_newton(model, phi).tip_deflection
    other = {"split": lambda: statics.split_iteration(model, phi),
             "partitioned": lambda: statics.partitioned_newton(model, phi),
             "second_order": lambda: statics.second_order_newton(model, phi)}[method]().tip_deflection
    # split: the paper's truncations (the split-iteration study: up to 1e-6); second order: the geometric stiffness's
    # change at 30 deg, 50 kg (about 1 %)
    assert abs(other - w) / abs(w) < {"split": 1e-6, "partitioned": 1e-10, "second_order": 0.03}[method]
    assert other != w or method == "partitioned"


def test_first_in_plane_frequency_at_ten_nodes():
    """Against the paper campaign's modal reference: 2.0311 Hz at 0 kg (the fine level 393 x 6 x 6, 48
    modes, half model, rigid-arm supports; its own error 0.001 %, reports/paper, 2026-12-14)."""
    from verify.ancf_cases import first_in_plane_frequency
    f = first_in_plane_frequency(assemble(PAPER, 10, NEW))
    assert abs(f / 2.0311 - 1) < 5e-4
    f_paper = first_in_plane_frequency(assemble(PAPER, 10, "paper"))
    assert abs(f_paper / 2.0311 - 1) > 0.02          # the paper's element at N = 10: 2.7 % high


def test_an_unknown_element_is_refused_by_name():
    with pytest.raises(ProblemError, match="unknown element formulation 'bogus'.*paper, assumed-shear"):
        check_element("bogus")
    with pytest.raises(ProblemError, match="unknown element"):
        assemble(PAPER, 4, "Paper")
