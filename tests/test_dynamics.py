"""Dynamics of the ANCF-FFR boom: luffing profiles, Newmark steps, impulses, natural frequencies."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ancf import constraints as cons
from ancf import dynamics as dyn
from ancf import __main__ as ancf_cli
from ancf import modes as ancf_modes
from ancf import statics
from problem import luffing
from ancf.assembly import assemble
from problem.boom import Boom


@pytest.fixture(scope="module")
def model10():
    return assemble(Boom(), 10)


@pytest.fixture(scope="module")
def paper_run(model10):
    return dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=1.0)


# --- the prescribed motion -------------------------------------------------------------------

def test_paper_profile_is_continuous_piecewise_linear():
    assert luffing.paper_motion(2.5) == (0.25, 0.1, 0.0)
    assert luffing.paper_motion(0.0) == (0.0, 0.0, 0.0)
    assert luffing.paper_motion(0.0, after=True)[1] == 0.1
    assert luffing.paper_motion(5.0) == (0.5, 0.1, 0.0)
    assert luffing.paper_motion(5.0, after=True) == (0.5, 0.0, 0.0)
    assert luffing.paper_motion(8.0) == (0.5, 0.0, 0.0)
    assert luffing.PAPER.jumps == (0.0, 5.0) and luffing.SMOOTHED.jumps == ()


def test_smoothed_profile_is_c1_and_its_derivatives_are_consistent():
    f = luffing.smoothed_motion
    h = 1e-6
    for t in (0.0, 0.5, 5.0, 5.5):                       # the ramps' ends: phi, phi_dot continuous
        lo, hi = f(t - h), f(t + h)
        assert abs(hi[0] - lo[0]) < 1e-6 and abs(hi[1] - lo[1]) < 1e-5
    for t in (0.2, 0.4, 2.0, 5.1, 5.3, 7.0):             # phi_dot, phi_ddot are the derivatives
        assert (f(t + h)[0] - f(t - h)[0]) / (2 * h) == pytest.approx(f(t)[1], abs=1e-8)
        assert (f(t + h)[1] - f(t - h)[1]) / (2 * h) == pytest.approx(f(t)[2], abs=1e-6)
    assert f(10.0) == (0.5, 0.0, 0.0)
    assert f(3.0)[0] == pytest.approx(0.3 - 0.025)


# --- the condensed step equations --------------------------------------------------------------

def test_tip_deflection_matches_the_model(model10, paper_run):
    e, phi = paper_run.final.e, paper_run.phi[-1]
    assert dyn.tip_deflection(model10, e, phi) == pytest.approx(model10.tip_deflection(e, phi), abs=1e-14)


# --- the luffing run ------------------------------------------------------------------------------

def test_constraints_stay_at_round_off_along_the_luffing_run(model10, paper_run):
    # |e| ~ 2 m at A2, so round-off of C is ~ 1e-15; 1e-13 m leaves no room for drift
    assert paper_run.constraint_residual.max() < 1e-13
    assert paper_run.t[-1] == 1.0 and paper_run.phi[-1] == pytest.approx(0.1)
    assert np.all(paper_run.iterations[1:] >= 1)


def test_the_step_satisfies_the_full_equations_of_motion(model10, paper_run):
    # eq. 60 on all 12N coordinates, not only the condensed ones: checks the Woodbury condensation
    s, phi = paper_run.final, paper_run.phi[-1]
    m = model10
    u = s.e - m.reference_coordinates(phi)
    local, c = cons.local_dofs(m), cons.Constraints.of(m.boom)
    r = m.mass_matrix @ s.a + m.stiffness_global(phi) @ u - m.gravity_force()
    r[local] -= c.moment_force(s.e[local]) - c.jacobian(s.e[local]).T @ s.multipliers
    scale = np.linalg.norm(m.gravity_force()) + np.linalg.norm(abs(m.stiffness_global(phi)) @ abs(u))
    assert np.linalg.norm(r) / scale < 1e-9


def test_frozen_tangent_and_newton_agree(model10, paper_run):
    frozen = dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=1.0, method="frozen-tangent")
    assert np.abs(frozen.tip_deflection - paper_run.tip_deflection).max() < 1e-10
    assert frozen.constraint_residual.max() < 1e-13
    # Newton converges quadratically, the frozen tangent linearly: never fewer iterations
    assert paper_run.iterations.sum() < frozen.iterations.sum()


def test_the_papers_split_iteration_per_step_is_close_to_newton_but_not_equal(model10, paper_run):
    paper = dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=1.0, method="split-iteration")
    relaxed = dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=0.05, method="split-iteration", p=0.6)
    diff = np.abs(paper.tip_deflection - paper_run.tip_deflection).max()
    swing = np.ptp(paper_run.tip_deflection)
    # the truncations cost something (not Newton in disguise), of the order of the static ones
    assert 1e-9 < diff / swing < 1e-4
    assert 1e-14 < paper.constraint_residual.max() < 1e-7
    n = relaxed.t.size
    np.testing.assert_allclose(relaxed.tip_deflection, paper.tip_deflection[:n], rtol=1e-8)
    assert relaxed.iterations[1:].mean() > paper.iterations[1:].mean()


def test_a_split_step_that_does_not_settle_says_when_and_why(model10):
    """p = 0.999 relaxes eq. 56 so much that its fixed point cannot settle in its 2000 iterations."""
    with pytest.raises(statics.ConvergenceError, match=r"did not settle at t = 0.001 s \(phi = 0.0001 rad\) in "
                                                       r"2000 iterations, p = 0.999; a p nearer 0"):
        dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=0.003, method="split-iteration", p=0.999)


@pytest.mark.parametrize("bad", [1.0, -0.5, "0"])
def test_dynamics_refuses_a_bad_p_or_method(model10, bad):
    with pytest.raises(ValueError, match=r"p must be a number in \[0, 1\)"):
        dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=0.01, method="split-iteration", p=bad)
    with pytest.raises(ValueError, match="unknown method 'split'"):
        dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=0.01, method="split")


def test_a_step_that_does_not_converge_says_when_and_how_far(model10):
    with pytest.raises(statics.ConvergenceError, match=r"t = 0\.001 s.*tolerance"):
        dyn.simulate(model10, luffing.PAPER, dt=1e-3, t_end=0.01, method="frozen-tangent", max_iter=1)


def test_impulse_gives_a_velocity_on_the_velocity_constraint(model10):
    s = dyn.initial_state(model10, luffing.PAPER)
    phi, phi_dot, _ = luffing.PAPER(0.0, after=True)
    v, impulses = dyn.impulse(model10, s.e, s.v, phi, phi_dot)
    local, c = cons.local_dofs(model10), cons.Constraints.of(model10.boom)
    J = np.zeros((cons.N_CONSTRAINTS, model10.n_dof))
    J[:, local] = c.jacobian(s.e[local])
    np.testing.assert_allclose(c.velocity(s.e[local], v[local], phi, phi_dot), 0.0, atol=1e-15)
    assert np.abs(J @ v).max() > 0.1 * 0.29          # the pin is really set in motion (rho phi_dot)
    # M dv = C_e^T Lambda: the momentum change acts only where the constraints act
    momentum = model10.mass_matrix @ (v - s.v)
    np.testing.assert_allclose(momentum, J.T @ impulses, atol=1e-12 * np.abs(impulses).max())
    # and the restart picks it up, with accelerations on the acceleration-level constraint
    r = dyn.restart(model10, s, luffing.PAPER)
    np.testing.assert_allclose(r.v, v, atol=1e-15)
    # d^2 C / dt^2 = 0 at the restart's a; a = M^{-1} (F - C_e^T lambda) cancels terms
    # ~ |M^{-1} C_e^T lambda| ~ 1e6 (the gradient coordinates carry little mass), so its round-off is ~ 1e-10
    np.testing.assert_allclose(c.acceleration(r.e[local], r.v[local], r.a[local], phi, phi_dot, 0.0), 0.0,
                               atol=1e-10)
    assert np.abs(J @ r.a).max() > 1e-3               # not zero for want of a curvature or C_tt


def test_results_converge_at_second_order_as_dt_halves(model10):
    # smoothed profile: no impulse, so the excited modes are resolved and Newmark is second order
    runs = [dyn.simulate(model10, luffing.SMOOTHED, dt=dt, t_end=1.0) for dt in (8e-3, 4e-3, 2e-3)]
    w = [r.tip_deflection[::k] for r, k in zip(runs, (1, 2, 4))]
    order = math.log2(np.abs(w[0] - w[1]).max() / np.abs(w[1] - w[2]).max())
    assert 1.8 < order < 2.2


# --- free vibration -----------------------------------------------------------------------------

def test_released_deflection_oscillates_at_the_first_frequency_and_conserves_energy():
    free = assemble(Boom(gravity=0.0, bending_moment=0.0), 10)
    sagged = statics.static_newton(assemble(Boom(bending_moment=0.0), 10), 0.0).e   # gravity's shape
    modes = ancf_modes.natural_modes(free, 0.0, 4)
    f1 = modes.frequencies[np.argmax(modes.in_plane_fraction > 0.99)]    # first in-plane mode
    hold = luffing.held(0.0)
    zero = np.zeros(free.n_dof)
    state = dyn.restart(free, dyn.State(0.0, sagged, zero, zero, np.zeros(7)), hold)
    nm = dyn.newmark(free, 5e-3)
    e0, K, M = free.reference_coordinates(0.0), free.stiffness_global(0.0), free.mass_matrix

    def energy(s):
        return 0.5 * s.v @ (M @ s.v) + 0.5 * (s.e - e0) @ (K @ (s.e - e0))

    E0, t, w, drift = energy(state), [], [], 0.0
    for _ in range(1000):                                                  # 5 s, ~10 periods
        state, _, _ = dyn.newmark_step(nm, state, hold)
        drift = max(drift, abs(energy(state) - E0) / E0)
        t.append(state.t)
        w.append(dyn.tip_deflection(free, state.e, 0.0))
    t, w = np.array(t), np.array(w)
    i = np.nonzero(np.sign(w[1:]) != np.sign(w[:-1]))[0]
    crossings = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    period = 2 * (crossings[-1] - crossings[0]) / (crossings.size - 1)
    assert crossings.size >= 18
    assert abs(1 / period - f1) / f1 < 0.01
    # the trapezoidal rule conserves energy for linear problems; the curved constraints of
    # eqs. 30, 31 break that only at second order in the (small) motion of A1
    assert drift < 1e-7


# --- natural frequencies against beam theory ---------------------------------------------------

def euler_bernoulli_frequency(boom: Boom, k_theta: float) -> float:
    """First bending frequency (Hz) of an Euler-Bernoulli beam on two supports with an overhang.

    x = 0 is A1: w = 0 and a rotational spring EI w'' = k_theta w'. x = a = |A1A2| is the pin:
    w = 0, slope and moment continuous. x = L is free (w'' = 0) with the tip mass m
    (EI w''' + m omega^2 w = 0). On each span w = A cos bx + B sin bx + C cosh bx + D sinh bx with
    b^4 = omega^2 rho A / (EI); the lowest root of the 8 x 8 determinant is found by bracketing.

    Why a spring at A1: the section at A1 is welded to the arm O-A1 (length H) hinged at O, so a
    rotation theta of the section moves A1 by H theta along the axis; A2 is pinned, so the span
    A1-A2 is stretched and resists with the axial stiffness EA / a: k_theta = EA H^2 / a (axial waves
    are ~ 700 Hz, far above the ~ 2 Hz bending mode, so the span acts as a static spring). This is
    the in-plane case. Out of the plane nothing constrains the section's rotation at A1 (eqs. 32, 33
    fix only z and the torsion), so that case is k_theta = 0, the simply supported overhang.
    k_theta = 0 and k_theta -> infinity (clamped) bracket every support at A1.
    """
    a, b = boom.pin_distance, boom.overhang
    EI, rho_A = boom.youngs_modulus * boom.second_moment, boom.density * boom.area

    def rows(beta, x):
        c, s, ch, sh = math.cos(beta * x), math.sin(beta * x), math.cosh(beta * x), math.sinh(beta * x)
        return np.array([[c, s, ch, sh],
                         [-s * beta, c * beta, sh * beta, ch * beta],
                         [-c * beta**2, -s * beta**2, ch * beta**2, sh * beta**2],
                         [s * beta**3, -c * beta**3, sh * beta**3, ch * beta**3]])

    def det(beta):
        z = np.zeros(4)
        r0, ra, rb = rows(beta, 0.0), rows(beta, a), rows(beta, b)
        return np.linalg.det(np.array([
            np.r_[r0[0], z], np.r_[r0[2] - k_theta / EI * r0[1], z],
            np.r_[ra[0], z], np.r_[z, r0[0]],
            np.r_[ra[1], -r0[1]], np.r_[ra[2], -r0[2]],
            np.r_[z, rb[2]], np.r_[z, rb[3] + boom.tip_mass / rho_A * beta**4 * rb[0]]]))

    betas = np.linspace(0.05, 4.0, 800) / boom.length
    values = [det(x) for x in betas]
    first = next(i for i in range(len(betas) - 1) if values[i] * values[i + 1] < 0)
    beta = brentq(det, betas[first], betas[first + 1], xtol=1e-15)
    return beta**2 * math.sqrt(EI / rho_A) / (2 * math.pi)


@pytest.mark.parametrize("tip_mass", [0.0, 50.0])
def test_first_bending_frequencies_match_beam_theory(tip_mass):
    boom = Boom(tip_mass=tip_mass)
    k_theta = boom.youngs_modulus * boom.area * boom.hinge_offset**2 / boom.pin_distance
    f_in = euler_bernoulli_frequency(boom, k_theta)
    f_out = euler_bernoulli_frequency(boom, 0.0)
    f_clamped = euler_bernoulli_frequency(boom, 1e6 * k_theta)
    assert f_out < f_in < f_clamped
    errors = []
    for n_nodes in (10, 28, 50):
        modes = ancf_modes.natural_modes(assemble(boom, n_nodes), 0.0, 3)
        kind = modes.in_plane_fraction > 0.5
        assert kind[:2].sum() == 1                  # one in-plane, one out-of-plane bending mode
        in_plane, out_of_plane = modes.frequencies[:2][kind[:2]][0], modes.frequencies[:2][~kind[:2]][0]
        errors.append(abs(in_plane - f_in) / f_in)
        assert abs(out_of_plane - f_out) / f_out < 0.015
    # the element is exact for constant curvature only: the error falls with N, to 0.1 % at N = 50
    # (shear and rotary inertia, left out of Euler-Bernoulli, are ~ 1e-4 at L / h ~ 60)
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-3
    # the first frequencies do not depend on the angle: gravity and the moment are not in K_g, M
    f_30 = ancf_modes.natural_frequencies(assemble(boom, 10), math.radians(30.0), 3)
    np.testing.assert_allclose(f_30, ancf_modes.natural_frequencies(assemble(boom, 10), 0.0, 3), rtol=1e-7)


# --- command line ---------------------------------------------------------------------------

def test_run_mode_writes_the_csv(tmp_path):
    out = tmp_path / "w.csv"
    assert ancf_cli.main(["--nodes", "4", "--tip-mass", "50", "--profile", "smoothed", "--dt", "0.01",
                     "--t-end", "0.1", "--output", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[1] == "t,phi,w,constraint_residual,iterations"
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[2:]])
    assert rows.shape == (11, 5) and rows[-1, 0] == pytest.approx(0.1)
    assert rows[0, 2] < 0.0                                          # sags under gravity
    assert list(tmp_path.iterdir()) == [out]                         # no temporary file left


@pytest.mark.parametrize("args,message", [
    (["--nodes", "1"], "at least 3"),
    (["--dt", "nan"], "dt: must be a positive number"),
    (["--t-end", "-1"], "t_end: must be a positive number"),
])
def test_cli_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "w.csv"
    assert ancf_cli.main([*args, "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
