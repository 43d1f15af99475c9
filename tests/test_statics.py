"""The boom's statics (eq. 37): constraints, moment, Newton, the paper's split iteration (section 2.5)
and our partitioned Newton, refinement."""
import math

import numpy as np
import pytest

from ancf import constraints as cons
from ancf.assembly import assemble, node_positions
from problem.boom import PAPER, ProblemError
from ancf import split
from ancf import statics
from ancf.statics import ConvergenceError, partitioned_newton, split_iteration, static_newton

PHI = math.radians(37.0)


def _perturbed_state(model, phi, seed=1):
    e = model.reference_coordinates(phi)
    return e + 1e-3 * np.random.default_rng(seed).standard_normal(e.size)


def test_node_placement_makes_a2_a_node():
    for n in (3, 4, 10, 16, 22, 28, 200):
        x, a2 = node_positions(PAPER, n)
        assert x.size == n and x[0] == 0.0 and x[-1] == pytest.approx(PAPER.length)
        assert x[a2] == pytest.approx(PAPER.pin_distance)
        assert np.all(np.diff(x) > 0)
    assert node_positions(PAPER, 4)[1] == 1          # the paper's Fig. 1: A1, A2 and two more nodes


def _local(model, e):
    return e[cons.local_dofs(model)]


def test_rigid_configuration_satisfies_the_constraints():
    model = assemble(PAPER, 10)
    c = cons.Constraints.of(PAPER)
    for phi in np.radians([0, 15, 30, 45, 60]):
        assert np.abs(c.value(_local(model, model.reference_coordinates(phi)), phi)).max() < 1e-15
    # the pin of eqs. 34, 35 is A2 of the rigid boom: A1 + |A1A2| e_x, A1 = H e_y (BENCHMARK.md sec. 2)
    R = np.array([[math.cos(PHI), -math.sin(PHI)], [math.sin(PHI), math.cos(PHI)]])
    np.testing.assert_allclose(c.pin(PHI), R @ [PAPER.pin_distance, PAPER.hinge_offset], rtol=1e-15)


def test_constraint_jacobian_and_curvature_against_finite_differences():
    model = assemble(PAPER, 7)
    c = cons.Constraints.of(PAPER)
    x = _local(model, _perturbed_state(model, PHI))
    J = c.jacobian(x)
    lam = np.random.default_rng(2).standard_normal(7)
    Hs = c.curvature(lam)
    h = 1e-6
    for k in range(cons.N_LOCAL):
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        # C is at most quadratic: central differences are exact up to round-off
        np.testing.assert_allclose(J[:, k], (c.value(xp, PHI) - c.value(xm, PHI)) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(Hs[:, k], (c.jacobian(xp).T @ lam - c.jacobian(xm).T @ lam) / (2 * h),
                                   atol=1e-8)
    assert np.array_equal(Hs, Hs.T)


def test_constraint_time_derivatives_along_a_trajectory():
    # x(t), phi(t) smooth and arbitrary: dC/dt and d^2C/dt^2 against central differences of C(x(t), phi(t))
    model = assemble(PAPER, 7)
    c = cons.Constraints.of(PAPER)
    x0 = _local(model, _perturbed_state(model, PHI))
    rng = np.random.default_rng(3)
    a1, a2 = rng.standard_normal(12), rng.standard_normal(12)
    x = lambda t: x0 + a1 * np.sin(t) + a2 * t * t
    v = lambda t: a1 * np.cos(t) + 2 * a2 * t
    a = lambda t: -a1 * np.sin(t) + 2 * a2
    phi = lambda t: PHI + 0.3 * t + 0.7 * t ** 3
    phi_dot = lambda t: 0.3 + 2.1 * t ** 2
    phi_ddot = lambda t: 4.2 * t
    t, h = 0.4, 1e-4
    C = lambda t: c.value(x(t), phi(t))
    np.testing.assert_allclose(c.velocity(x(t), v(t), phi(t), phi_dot(t)), (C(t + h) - C(t - h)) / (2 * h),
                               atol=1e-7)
    np.testing.assert_allclose(c.acceleration(x(t), v(t), a(t), phi(t), phi_dot(t), phi_ddot(t)),
                               (C(t + h) - 2 * C(t) + C(t - h)) / h ** 2, atol=1e-5)


def test_moment_force_is_the_work_of_the_moment_and_its_derivative():
    model = assemble(PAPER, 7)
    c = cons.Constraints.of(PAPER)
    x = _local(model, _perturbed_state(model, PHI))
    theta = lambda x: math.atan2(-x[9], x[10])      # rotation of A2's section about r3 (eq. 27)
    h = 1e-7
    Q, dQ = c.moment_force(x), c.moment_stiffness(x)
    for k in range(cons.N_LOCAL):
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        assert Q[k] == pytest.approx(PAPER.bending_moment * (theta(xp) - theta(xm)) / (2 * h), abs=1e-5)
        np.testing.assert_allclose(dQ[:, k], (c.moment_force(xp) - c.moment_force(xm)) / (2 * h), atol=1e-3)
    # for the rigid boom the section turns by phi and M_B is counter-clockwise about +r3
    assert theta(_local(model, model.reference_coordinates(PHI))) == pytest.approx(PHI)


def test_terms_are_the_force_and_tangent_of_newton():
    # g = Q_M - C_x^T lambda and G = dg/dx, against finite differences of g
    model = assemble(PAPER, 7)
    c = cons.Constraints.of(PAPER)
    x = _local(model, _perturbed_state(model, PHI))
    lam = 1e3 * np.random.default_rng(4).standard_normal(7)
    C, J, g, G = c.terms(x, lam, PHI)
    h = 1e-7
    for k in range(cons.N_LOCAL):
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        np.testing.assert_allclose(G[:, k], (c.terms(xp, lam, PHI)[2] - c.terms(xm, lam, PHI)[2]) / (2 * h),
                                   atol=1e-3)
    assert c.terms(x, lam, PHI, exact=False)[3] is None


@pytest.mark.parametrize("tip_mass", [0.0, 50.0])
def test_newton_reaches_round_off_and_the_partitioned_newton_agrees(tip_mass):
    model = assemble(PAPER.with_(tip_mass=tip_mass), 16)
    for phi in np.radians([0, 30, 60]):
        a = static_newton(model, phi)
        b = partitioned_newton(model, phi)
        assert a.residual < 1e-14 and a.constraint_residual < 1e-15
        assert a.iterations <= 4
        # both solve eq. 37; the system is stiff (axial vs bending), so w agrees to ~1e-10
        assert b.tip_deflection == pytest.approx(a.tip_deflection, rel=1e-8)
        assert np.abs(cons.Constraints.of(model.boom).value(_local(model, b.e), phi)).max() < 1e-13


@pytest.mark.parametrize("n_nodes, tip_mass", [(4, 0.0), (28, 50.0)])
def test_the_papers_split_iteration_is_an_approximation_independent_of_p(n_nodes, tip_mass):
    model = assemble(PAPER.with_(tip_mass=tip_mass), n_nodes)
    for phi in np.radians([0, 45]):
        exact = static_newton(model, phi)
        a, b = split_iteration(model, phi), split_iteration(model, phi, p=0.6)
        assert b.iterations > a.iterations                    # p relaxes eq. 56: slower, same fixed point
        assert b.tip_deflection == pytest.approx(a.tip_deflection, rel=1e-9)
        error = abs(a.tip_deflection - exact.tip_deflection) / abs(exact.tip_deflection)
        # Bound (ours): the truncations drop terms of second order in the displacements, i.e. in the
        # section rotations ~ |w| / L, against first-order terms kept, so |dw| / |w| <= (|w| / L)^2.
        assert 1e-10 < error < (exact.tip_deflection / PAPER.length) ** 2
        # it does not satisfy eq. 37 exactly: the truncation leaves residuals (Newton's are round-off)
        assert a.residual > 1e3 * exact.residual and a.constraint_residual > 1e-13


def _old_dependent_set_jacobian(model, phi):
    """C_e at the rigid boom on the index set used before N1: A1 r2 r3 ry1 ry3 and A2 r."""
    J = cons.Constraints.of(model.boom).jacobian(_local(model, model.reference_coordinates(phi)))
    return J[:, [1, 2, 3, 5, 6, 7, 8]], J[:, split.D_LOCAL]


def test_the_papers_index_set_solves_at_75_and_90_degrees_where_the_old_one_is_singular():
    model = assemble(PAPER.with_(tip_mass=50.0), 10)
    for deg in (75.0, 90.0):
        phi = math.radians(deg)
        exact, paper = static_newton(model, phi), split_iteration(model, phi)
        part = partitioned_newton(model, phi)
        assert part.tip_deflection == pytest.approx(exact.tip_deflection, rel=1e-8)
        assert abs(paper.tip_deflection / exact.tip_deflection - 1) < 1e-4
        old, n1 = _old_dependent_set_jacobian(model, phi)
        # with N1 the (Pi1, Pi2) block on (e1, e2) has determinant 2 (r . r_y) = 2H at every angle
        assert abs(np.linalg.det(n1[:2, :2])) == pytest.approx(2 * PAPER.hinge_offset, rel=1e-12)
    assert abs(np.linalg.det(old)) < 1e-15 * abs(np.linalg.det(n1))      # 2 H^2 cos(phi)^2 = 0 at 90 deg


@pytest.mark.parametrize("bad", [-0.1, 1.0, 1.5, float("nan"), "0.3", True, None])
def test_a_bad_p_is_refused_with_what_p_means(bad):
    model = assemble(PAPER, 4)
    with pytest.raises(ValueError, match=r"p must be a number in \[0, 1\).*splitting parameter"):
        split_iteration(model, 0.3, p=bad)


def test_equilibrium_balances_the_weight():
    # The multipliers are the support reactions: with no applied moment, the vertical reactions of
    # eqs. 31 and 35 carry the whole weight rho A L g + m g.
    boom = PAPER.with_(tip_mass=50.0, bending_moment=0.0)
    model = assemble(boom, 10)
    s = static_newton(model, 0.0)
    J = cons.Constraints.of(boom).jacobian(_local(model, s.e))
    reaction = -(J.T @ s.multipliers)                   # force of the supports on A1's r, r_y, A2's r
    weight = (boom.density * boom.area * boom.length + boom.tip_mass) * boom.gravity
    assert reaction[1] + reaction[7] == pytest.approx(weight, rel=1e-10)


def test_tip_deflection_is_converged_at_28_nodes():
    # Refinement study: N = 28 against N = 200 (the element error falls as h^2, test_beam_limits).
    for tip_mass in (0.0, 50.0):
        boom = PAPER.with_(tip_mass=tip_mass)
        for phi in np.radians([0, 60]):
            w28 = static_newton(assemble(boom, 28), phi).tip_deflection
            w200 = static_newton(assemble(boom, 200), phi).tip_deflection
            assert abs(w28 / w200 - 1) < 0.01


def test_deflection_falls_with_the_angle_like_the_gravity_component():
    model = assemble(PAPER.with_(bending_moment=0.0), 10)
    w0 = static_newton(model, 0.0).tip_deflection
    w60 = static_newton(model, math.radians(60)).tip_deflection
    assert w0 < 0 and w60 == pytest.approx(0.5 * w0, rel=1e-3)    # small-deflection: w ~ cos(phi)


def test_a_solve_that_does_not_converge_says_so():
    model = assemble(PAPER, 10)
    with pytest.raises(ConvergenceError, match="did not converge.*residual"):
        partitioned_newton(model, 0.3, max_iter=1)
    with pytest.raises(ConvergenceError, match="did not settle.*p = 0.9"):
        split_iteration(model, 0.3, p=0.9, max_iter=20)
    with pytest.raises(ValueError, match="relaxation.*not the paper's p"):
        partitioned_newton(model, 0.3, relaxation=2.5)


@pytest.mark.parametrize("bad", [float("nan"), "30", 4.0])
def test_bad_angle_is_rejected(bad):
    with pytest.raises(ProblemError, match="angle"):
        static_newton(assemble(PAPER, 4), bad)


@pytest.mark.parametrize("bad", [1, 2, 4.5, True])
def test_too_few_or_non_integer_nodes_are_rejected(bad):
    with pytest.raises(ProblemError, match="nodes"):
        assemble(PAPER, bad)


def test_the_small_deformation_judge_warns_on_a_30_m_boom_and_not_on_the_papers():
    from ancf.statics import small_deformation_warning
    from verify.ancf_cases import static_case
    for angle in (0.0, 60.0, 90.0):
        for m in (0.0, 50.0):
            record = static_case(PAPER.with_(tip_mass=m), 28, angle)
            assert record["small_deformation_warning"] is None
            assert record["w_over_length"] == pytest.approx(abs(record["w_ancf"]) / PAPER.length)
    long_boom = PAPER.with_(length=30.0, pin_distance=5.0)          # the same 0.1 m section
    record = static_case(long_boom, 28, 0.0)
    assert record["w_over_length"] > 0.5                               # w = -25.6 m: meaningless
    assert "not a prediction" in record["small_deformation_warning"]
    # each measure alone can raise it: a bend by M_B with little deflection, an upright slender boom
    from ancf.statics import MAX_SECTION_ROTATION, MAX_W_OVER_LENGTH, section_rotations
    model = assemble(PAPER.with_(gravity=0.0, bending_moment=5e5, pin_distance=7.0), 28)   # short overhang
    s = static_newton(model, 0.0)
    assert abs(s.tip_deflection) / PAPER.length < MAX_W_OVER_LENGTH
    assert np.abs(section_rotations(model, s.e, 0.0)).max() > MAX_SECTION_ROTATION
    assert small_deformation_warning(model, s.e, 0.0)
    upright = assemble(PAPER.with_(height=0.04, width=0.04, bending_moment=0.0), 28)
    s = static_newton(upright, math.radians(90.0))
    assert abs(s.tip_deflection) < 1e-3 and small_deformation_warning(upright, s.e, s.phi)
    assert statics.axial_load_ratio(upright.boom, s.phi) > statics.MAX_AXIAL_RATIO
    # the axial ratio is Greenhill's and Euler's columns: at their critical loads it is 1
    EI, c = PAPER.youngs_modulus * PAPER.second_moment, PAPER.overhang
    column = PAPER.with_(density=7.837 * EI / c ** 3 / (PAPER.area * PAPER.gravity))
    assert statics.axial_load_ratio(column, math.pi / 2) == pytest.approx(1.0, rel=1e-12)
    tip = PAPER.with_(density=1e-3, tip_mass=math.pi ** 2 * EI / (4 * c * c) / PAPER.gravity)
    assert statics.axial_load_ratio(tip, math.pi / 2) == pytest.approx(1.0, rel=1e-6)
    assert statics.axial_load_ratio(PAPER, -0.5) == 0.0                       # hanging down: tension


def test_the_table_prints_the_warning_beside_the_number(tmp_path):
    from tests.cli import run_module
    config = tmp_path / "long.toml"
    config.write_text("[boom]\nlength = 30.0\npin_distance = 5.0\n")
    long_boom = run_module("verify", "table", "--config", str(config), "--csv", str(tmp_path / "long.csv"))
    paper = run_module("verify", "table", "--csv", str(tmp_path / "paper.csv"))
    assert long_boom.returncode == 0 and paper.returncode == 0
    row = next(line for line in long_boom.stdout.splitlines() if line.lstrip().startswith("28 "))
    assert row.count("!") == 5 and "not a prediction" in long_boom.stdout     # every angle marked, and why
    assert "!" not in paper.stdout and "not a prediction" not in paper.stdout
