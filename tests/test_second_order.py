"""Second-order ANCF-FFR (ancf/geometric.py), the nonlinear solid (reference/nonlinear.py) and the second
gate row (verify/studies/second_order.py)."""
import math

import numpy as np
import pytest
import scipy.sparse as sp

from ancf import dynamics, geometric, split, statics

from problem import luffing
from ancf import constraints as cons
from ancf.assembly import BoomModel, assemble, line_matrices, rotate, unrotate
from problem.boom import PAPER, Boom, frame
from verify import metrics, verdict
from verify.studies import second_order
from verify.cache import ResultCache
from verify.config import CampaignError
from verify.campaign import load_campaign, run_campaign
from verify.report import write_report

from .cli import run_module


def _random_N(model, seed=1):
    return np.random.default_rng(seed).normal(scale=1e3, size=geometric.gauss_points(model).shape)


def test_geometric_stiffness_is_symmetric_linear_in_N_and_vanishes_without_it():
    model = assemble(PAPER, 10)
    N = _random_N(model)
    K = geometric.geometric_stiffness(model, N)
    scale = abs(K).max()
    assert scale > 0 and abs(K - K.T).max() <= 1e-14 * scale
    assert abs(geometric.geometric_stiffness(model, 2.5 * N) - 2.5 * K).max() <= 1e-13 * scale
    assert geometric.geometric_stiffness(model, np.zeros_like(N)).count_nonzero() == 0
    P = model.rotation(0.7)                       # k (x) I_3 commutes with I (x) R: one matrix in every frame
    assert abs(P @ K @ P.T - K).max() <= 1e-13 * scale
    u = np.random.default_rng(3).normal(size=model.n_dof)
    assert np.abs(geometric.sigma_force(model, N, u) - K @ u).max() <= 1e-12 * scale * np.abs(u).max()


def test_geometric_stiffness_of_a_constant_force_is_the_consistent_beam_form():
    """N constant on one element: u_y^T K_sigma u_y for a cubic Hermite u_y(x) equals N int (u_y')^2 dx,
    the closed form of the consistent geometric stiffness (the section terms vanish for u_y(x) alone)."""
    boom = Boom()
    x = np.array([0.0, 0.4, 1.1])
    m, K, q = line_matrices(boom, x)
    model = BoomModel(boom=boom, n_nodes=3, x=x, a2_node=1, mass_scalar=m, stiffness=K, weight_scalar=q)
    N = -1234.5
    Ks = geometric.geometric_stiffness(model, np.full(geometric.gauss_points(model).shape, N))
    f = lambda s: 0.3 * s ** 3 - s ** 2 + 0.2 * s                   # a cubic: exact in the elements
    df = lambda s: 0.9 * s ** 2 - 2 * s + 0.2
    u = np.zeros(model.n_dof)
    u[12 * np.arange(3) + 1], u[12 * np.arange(3) + 4] = f(x), df(x)  # r_y and r_x,y of every node
    g, w = np.polynomial.legendre.leggauss(6)
    s = 0.55 * (g + 1)
    assert u @ Ks @ u == pytest.approx(N * 0.55 * np.sum(w * df(s) ** 2), rel=1e-12)


def test_without_gravity_the_second_order_model_is_the_linear_one():
    """Gravity off and no tip mass: no weight, so no axial force in the overhang; what is left is the pin
    force's axial part in A1-A2 (the moment M_B is reacted by a couple between O and A2, whose component
    along O-A2 the stiffness decides), a few 100 N against a buckling load of MN for the short span:
    w moves by less than 2e-4 of itself (the moment's w is 1.4 mm). With gravity, by 1e-2 at 60 deg."""
    model = assemble(PAPER.with_(gravity=0.0), 16)
    for phi in (0.0, 1.0):
        linear, second = statics.static_newton(model, phi), statics.static_newton(model, phi, second_order=True)
        assert abs(second.tip_deflection - linear.tip_deflection) <= 2e-4 * abs(linear.tip_deflection)
    heavy = assemble(PAPER, 16)
    linear, second = (statics.static_newton(heavy, math.radians(60.0)),
                      statics.static_newton(heavy, math.radians(60.0), second_order=True))
    assert abs(second.tip_deflection - linear.tip_deflection) > 1e-2 * abs(linear.tip_deflection)


def _column(length=10.0, h=0.05, n_nodes=101):
    """A pin-pin ANCF column along x: node 0's r fixed, the last node's r_y, r_z fixed, torsion fixed."""
    boom = Boom(length=length, height=h, width=h, hinge_offset=h, pin_distance=length / 2, gravity=0.0)
    x = np.linspace(0.0, length, n_nodes)
    m, K, q = line_matrices(boom, x)
    model = BoomModel(boom=boom, n_nodes=n_nodes, x=x, a2_node=1, mass_scalar=m, stiffness=K, weight_scalar=q)
    fixed = np.array([0, 1, 2, 12 * (n_nodes - 1) + 1, 12 * (n_nodes - 1) + 2, 8])
    free = np.setdiff1d(np.arange(model.n_dof), fixed)
    return model, free


@pytest.mark.parametrize("ratio", [0.3, 0.6, 0.9])
def test_an_imperfect_column_amplifies_as_euler_says(ratio):
    """Initial imperfection v0 = a sin(pi x / L) under the axial force P = ratio P_cr, P_cr = pi^2 E I / L^2
    (Euler, pin-pin): the midspan deflection is a / (1 - P / P_cr) (Timoshenko & Gere, Theory of Elastic
    Stability, sec. 1.11). (K + K_sigma) u = -K_sigma u0 with u0 the interpolated imperfection. The
    discrete P_cr converges to Euler's as the element length squared (the section slope r_y is linear on
    an element; 20, 50, 100 elements: 1.8e-2, 2.4e-3, 2.0e-4 off at 0.9) and the element's shear
    flexibility (G = E / 2) lowers it by 2 pi^2 h^2 / (12 L^2) = 4e-5; at 100 elements the bound 1e-3 is
    above both and far below the linear model's miss (a factor 1 / (1 - ratio))."""
    model, free = _column()
    b = model.boom
    L, a = b.length, 1e-3 * b.length
    P_cr = math.pi ** 2 * b.youngs_modulus * b.second_moment / L ** 2
    Ks = geometric.geometric_stiffness(model, np.full(geometric.gauss_points(model).shape, -ratio * P_cr))
    u0 = np.zeros(model.n_dof)
    u0[12 * np.arange(model.n_nodes) + 1] = a * np.sin(math.pi * model.x / L)
    u0[12 * np.arange(model.n_nodes) + 4] = a * math.pi / L * np.cos(math.pi * model.x / L)
    A = (model.stiffness.tocsc() + Ks)[free][:, free]
    u = np.zeros(model.n_dof)
    u[free] = sp.linalg.spsolve(A, -(Ks @ u0)[free])
    mid = 12 * (model.n_nodes // 2) + 1
    amplification = (u[mid] + u0[mid]) / a
    assert amplification == pytest.approx(1 / (1 - ratio), rel=1e-3)


def test_second_order_statics_is_the_direct_solve_of_K_plus_K_sigma():
    """The fixed point on one factorization of K equals Newton on the condensed K + K_sigma(N) assembled
    and factorized, N the axial force of that solution (ancf.split.condense of the sum)."""
    model, phi = assemble(PAPER.with_(tip_mass=50.0), 16), math.radians(60.0)
    second = statics.static_newton(model, phi, second_order=True)
    N = geometric.axial_force(model, second.e, second.multipliers, phi, deformed=True)
    K_sigma = geometric.scalar_geometric_stiffness(model, N).kron_identity(3)
    summed = BoomModel(**{**model.__dict__, "stiffness": model.stiffness + K_sigma})
    st = statics._Statics(summed, phi)
    c = split.condense(summed.stiffness, summed)
    q = split.at_angle(c, st.R, st.e0[cons.local_dofs(summed)], unrotate(st.Q, st.R), phi, summed.boom)
    u_D, X, lam, f_X, _, _ = split.condensed_newton(q, np.zeros(7), np.zeros(4), np.zeros(7))
    direct = summed.tip_deflection(st.e0 + statics._full_displacement(st, c, q, u_D, X, f_X), phi)
    assert abs(second.tip_deflection - direct) <= 1e-9 * abs(direct)
    assert second.residual < 1e-10


# The exactly iterated Newmark step of the second-order model, against which the lagged one is checked.

def iterated_step(nm, state, profile, sigma, passes: int = 4, **options):
    """ancf.dynamics.newmark_step repeated with K_sigma u at the previous pass's u (floating frame,
    sigma_displacement): the fixed point solves (A + K_sigma) u = b exactly. Returns as newmark_step."""
    new, iterations, residual = dynamics.newmark_step(nm, state, profile, sigma=sigma, **options)
    for _ in range(passes - 1):
        phi = profile(new.t)[0]
        R = frame(phi)
        u_bar = unrotate(new.e - rotate(nm.e0_bar, R), R)
        new, its, residual = dynamics.newmark_step(nm, state, profile, sigma=sigma, sigma_displacement=u_bar,
                                                   **options)
        iterations += its
    return new, iterations, residual


def _history(model, profile, dt, steps, step):
    sigma = geometric.DynamicSigma(model)
    nm = dynamics.newmark(model, dt)
    state = dynamics.restart(model, dynamics.initial_state(model, profile, True), profile, sigma)
    w = []
    for _ in range(steps):
        state = step(nm, state, sigma)
        w.append(dynamics.tip_deflection(model, state.e, profile(state.t)[0]))
    return np.array(w)


def test_lagged_K_sigma_in_a_step_is_below_newmarks_own_error():
    """K_sigma u at the last step's displacement u_n (one solve a step) against the step iterated to
    (A + K_sigma) u = b, 0.3 s of the paper profile from its impulse, N = 10, 50 kg: the difference is
    below a fifth of what halving the step changes (Newmark's own error) and below 2e-4 of the swing."""
    model, profile = assemble(PAPER.with_(tip_mass=50.0), 10), luffing.PAPER
    lagged = _history(model, profile, 1e-3, 300, lambda nm, s, sg: dynamics.newmark_step(nm, s, profile, sigma=sg)[0])
    iterate = lambda nm, s, sg: iterated_step(nm, s, profile, sg, passes=4)[0]
    iterated = _history(model, profile, 1e-3, 300, iterate)
    halved = _history(model, profile, 5e-4, 600, iterate)[1::2]
    gap = np.abs(lagged - iterated).max()
    assert gap < 0.2 * np.abs(halved - iterated).max() and gap < 2e-4 * np.ptp(iterated)


def test_second_order_dynamics_is_stable_with_fine_elements():
    """N = 200 (elements of 4 cm, stiff modes far above 1 / dt) through the impulse and 0.5 s of luffing;
    with K_sigma at the Newmark predictor this diverged within 0.9 s."""
    model = assemble(PAPER, 200)
    result = dynamics.simulate(model, luffing.PAPER, dt=1e-3, t_end=1.0, second_order=True)
    linear = dynamics.simulate(model, luffing.PAPER, dt=1e-3, t_end=1.0)
    assert np.abs(result.tip_deflection - linear.tip_deflection).max() < 2e-2 * np.ptp(linear.tip_deflection)


def test_second_order_dynamics_at_a_held_angle_stays_at_its_static_state():
    """The boom held at 30 deg from the second-order static state (rigid tangent in N, as the steps take
    it): w stays at it to 1e-9 for 0.5 s, while the linear model's static state is 0.7 % away."""
    model = assemble(PAPER, 10)
    phi = math.radians(30.0)
    result = dynamics.simulate(model, luffing.held(phi), dt=1e-3, t_end=0.5, second_order=True)
    static = statics.second_order_newton(model, phi, deformed=False).tip_deflection
    assert result.tip_deflection[0] == pytest.approx(static, rel=1e-12)
    assert np.abs(result.tip_deflection - static).max() <= 1e-9 * abs(static)
    assert abs(statics.static_newton(model, phi).tip_deflection - static) > 5e-3 * abs(static)


def test_the_api_and_the_table_select_the_second_order_model(tmp_path):
    model = assemble(PAPER, 10)
    a = statics.METHODS["newton"](model, 1.0, second_order=True)
    assert a.tip_deflection == statics.second_order_newton(model, 1.0).tip_deflection
    assert a.method == "newton (second order)"
    out = run_module("verify", "table", "--second-order", "--angles", "60", "--csv", str(tmp_path / "t.csv"),
                     timeout=300)
    assert out.returncode == 0, out.stderr
    assert "second-order ANCF-FFR" in out.stdout and "-1.306%" in out.stdout.replace(" ", "")
    # the CSV holds the second-order w and its change in their own columns, the same numbers
    import csv
    rows = list(csv.DictReader((tmp_path / "t.csv").open()))
    assert len(rows) == 10 and {"w_second_order", "second_order_change"} <= set(rows[0])
    for r in rows:
        w, w2 = float(r["w_newton"]), float(r["w_second_order"])
        assert float(r["second_order_change"]) == pytest.approx((w2 - w) / abs(w), rel=1e-12) and w2 != w
        if r["n_nodes"] == "10" and r["tip_mass"] == "0.0":
            assert w2 == pytest.approx(statics.second_order_newton(model, math.radians(60)).tip_deflection,
                                       rel=1e-12)


def test_campaign_settings_of_the_second_order_part(tmp_path):
    base = ("[static]\nangles_deg = [60]\ntip_masses = [0.0]\nnode_counts = [10]\n"
            "[reference]\nsolid_levels = []\n[acceptance]\ngated_nodes = 10\n")
    f = tmp_path / "c.toml"
    f.write_text(base.replace("[reference]\n", "[reference]\nnonlinear_level = \"coarse\"\n"))
    with pytest.raises(CampaignError, match="nonlinear_levels"):
        load_campaign(f)
    f.write_text(base.replace("[static]\n", "[static]\nsecond_order = 1\n"))
    with pytest.raises(CampaignError, match="second_order: must be true or false"):
        load_campaign(f)
    f.write_text(base.replace("[static]\n", "[static]\nsecond_order = true\n"))
    results = run_campaign(load_campaign(f), cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    part = results["second_order"]
    assert len(part["ancf"]) == 1 and part["levels"] == {} and metrics.nonlinear_gap(results) is None
    assert second_order.judge(results) is None          # no nonlinear solid: not evaluated
    md = (write_report(results, verdict.evaluate(results), tmp_path / "report") / "summary.md").read_text()
    assert "Second gate row: not evaluated" in md


# --- with the nonlinear solid (dolfinx) ---------------------------------------------------------

@pytest.fixture(scope="module")
def coarse_nonlinear(quick_report):
    """The nonlinear solid of the coarse level, every case of the quick campaign, with the step/tolerance
    check (the quick campaign's first nonlinear level; tests/conftest.py computes it once a session)."""
    return quick_report[1]["second_order"]["levels"]["coarse"]


def _results(levels: dict, ancf_boom):
    ancf = [second_order.ancf_case(ancf_boom.with_(tip_mass=50.0), 28, a) for a in (0.0, 60.0)]
    return {"campaign": {"gated_nodes": 28, "tolerance": 0.01},
            "second_order": {"ancf": ancf, "levels": levels, "nonlinear_levels": list(levels),
                             "gated_nodes": 28, "tolerance": 0.01}}


@pytest.mark.solid
def test_the_nonlinear_solid_is_converged_in_load_step_and_tolerance(coarse_nonlinear):
    """Half the load step and the tolerance 100 times tighter move w by less than 0.01 % on the case the
    nonlinearity moves most; that change linear -> nonlinear is far larger (1.7 % at 60 deg, 50 kg)."""
    check = second_order.step_check({"nonlinear_levels": ["coarse"], "levels": {"coarse": coarse_nonlinear}}, 1e-4)
    assert check["passed"] and check["move"] < 1e-4
    most = max(coarse_nonlinear["cases"], key=lambda c: abs(c["w"] - c["w_linear"]) / abs(c["w_linear"]))
    assert (check["angle_deg"], check["tip_mass"]) == (most["angle_deg"], most["tip_mass"])
    assert sum("w_check" in c for c in coarse_nonlinear["cases"]) == 1
    case = {c["angle_deg"]: c for c in coarse_nonlinear["cases"]}[60.0]
    assert abs(case["w"] - case["w_linear"]) > 1e-2 * abs(case["w_linear"])
    assert coarse_nonlinear["half"] and coarse_nonlinear["support"] == "rigid-arm"


@pytest.fixture(scope="module")
def paper_nonlinear(quick_report):
    """The nonlinear solid of the paper level (the second level of the estimate), the quick campaign's."""
    return quick_report[1]["second_order"]["levels"]["paper"]


@pytest.mark.solid
def test_the_second_gate_row_fails_for_a_perturbed_model(coarse_nonlinear, paper_nonlinear):
    """Second-order ANCF at N = 28 passes against the nonlinear solid (coarse and paper levels, the
    reference's own error estimated with order 2 assumed) at 1 % and fails with E 2 % off; the change
    linear -> second order matches the solid's within 0.1 % of w (the paper level against the coarse)."""
    levels = {"coarse": coarse_nonlinear, "paper": paper_nonlinear}
    judged = second_order.judge(_results(levels, PAPER))
    assert judged["passed"] and not judged["failing"]
    assert all(0 < r["error_nonlinear"] < 1e-3 for r in judged["rows"])
    assert all(r["change_difference"] < 1e-3 for r in judged["rows"])
    stiff = PAPER.with_(youngs_modulus=1.02 * PAPER.youngs_modulus)
    judged = second_order.judge(_results(levels, stiff))
    assert judged["passed"] is False and len(judged["failing"]) == 2


@pytest.mark.solid
def test_a_nonlinear_solid_that_misses_its_step_check_target_fails_the_row(coarse_nonlinear, paper_nonlinear):
    """Issue 36, 1: the step check's target is [acceptance] step_check_target, and judged: a reference whose w moves
    more than it when the load step is halved does not verify the row (a target below what it moved here)."""
    results = _results({"coarse": coarse_nonlinear, "paper": paper_nonlinear}, PAPER)
    check = second_order.step_check(results["second_order"], 1e-4)
    results["campaign"]["step_check_target"] = check["move"] / 2
    judged = second_order.judge(results)
    assert not judged["passed"] and any("step_check_target" in f for f in judged["failing"])


@pytest.mark.solid
def test_two_realizations_of_the_nonlinear_solid_agree(coarse_nonlinear):
    """The campaign's nonlinear solid (reference/nonlinear.py: rigid-arm supports, half model, a frozen
    tangent on one factorization) against a second realization (reference/solid.py
    nonlinear_tip_deflections: stiff-arm supports, whole section, dolfinx's full Newton), coarse level,
    60 deg, 50 kg: their changes linear -> nonlinear (1.7 % of w) agree to 1e-5 of w (seen 1.2e-6)."""
    from reference import solid
    case = {c["angle_deg"]: c for c in coarse_nonlinear["cases"]}[60.0]
    ours = (case["w"] - case["w_linear"]) / abs(case["w_linear"])
    w_nl = solid.nonlinear_tip_deflections(PAPER, "coarse", [60.0], [50.0])[(60.0, 50.0)]
    w_lin = solid.static_tip_deflections(PAPER, "coarse", [60.0], [50.0], support="stiff-arm")[(60.0, 50.0)]
    second = (w_nl - w_lin) / abs(w_lin)
    assert abs(ours) > 0.01 and abs(ours - second) < 1e-5


@pytest.mark.solid
def test_a_case_on_another_cases_tangent_converges_to_its_own_solution(monkeypatch):
    """The nonlinear solid factorizes one tangent, the first case's, for every case (reference/nonlinear.py):
    a case solved on another case's tangent (Anderson-accelerated) gives the w of a fresh solid that solves
    it on its own tangent, to the tolerance, and w_linear bit for bit; a load step that does not converge
    on the shared tangent within SHARED_MAX_ITERATIONS starts again on a tangent of its own, re-assembled
    in the same matrices and factorized again in the same KSP (MUMPS's ordering kept), whose operator
    built from the unconstrained assembly is the one assembled with the conditions, entry for entry
    (coarse level)."""
    from reference import fenicsx, nonlinear, solid, supports
    load = lambda a, m: solid.case_load(PAPER, math.radians(a), m)

    def alone(a, m):
        fresh = nonlinear.NonlinearSolid(PAPER, "coarse")
        try:
            return fresh.solve(load(a, m))
        finally:
            fresh.destroy()

    shared = nonlinear.NonlinearSolid(PAPER, "coarse")
    try:
        shared.solve(load(60.0, 50.0))
        again = shared.solve(load(0.0, 0.0))
        monkeypatch.setattr(nonlinear, "SHARED_MAX_ITERATIONS", 2)
        forced = shared.solve(load(30.0, 0.0))
        factor = shared._tangent.ksp.getPC().getFactorMatrix()
        assert factor.getMumpsInfog(7) == supports.ORDERINGS[supports.ORDERING]
        tangent = shared._tangent
        direct = fenicsx.assemble_matrix(tangent.form, tangent.bcs)
        direct.axpy(-1.0, tangent.B)
        assert direct.norm() == 0.0
        direct.destroy()
    finally:
        shared.destroy()
    own, own_30 = alone(0.0, 0.0), alone(30.0, 0.0)
    assert again["own_tangent"] == 0 and again["iterations"] > own["iterations"]
    assert abs(again["w"] - own["w"]) < 1e-9 * abs(own["w"])
    assert again["w_linear"] == own["w_linear"]
    assert forced["own_tangent"] == 1 and forced["iterations"] == 2 + own_30["iterations"]
    assert abs(forced["w"] - own_30["w"]) < 1e-9 * abs(own_30["w"])


# --- the nonlinear solid on booms of other proportions: adaptive load steps, limit points --------

# A slender boom (L / h = 100) with a light M_B: its own mass is 50 kg, and with a tip mass of some
# hundred kg the nonlinearity is some ten per cent, which one load step does not get over.
SLENDER = Boom(length=4.0, height=0.04, width=0.04, pin_distance=1.0, hinge_offset=0.1, bending_moment=10)


@pytest.mark.solid
def test_anderson_step_never_raises(monkeypatch):
    """Non-finite input, or finite increments whose normal equations overflow, give None (the caller halves
    the load step); a failing least-squares solve gives the plain step x + f. Before, numpy's
    LinAlgError (a SystemError with Debian's OpenBLAS) went through to the user."""
    from mpi4py import MPI
    from reference import nonlinear
    comm = MPI.COMM_SELF
    x, f = np.ones(4), np.full(4, 0.5)
    history = []
    assert np.array_equal(nonlinear.anderson_step(x, f, history, comm), x + f)
    assert nonlinear.anderson_step(x, np.array([0.1, np.nan, 0.0, 0.0]), list(history), comm) is None
    assert nonlinear.anderson_step(x, np.array([0.1, np.inf, 0.0, 0.0]), list(history), comm) is None
    assert nonlinear.anderson_step(x, np.full(4, 1e200), list(history), comm) is None   # dF^T dF overflows

    def fails(*args, **kwargs):
        raise np.linalg.LinAlgError("SVD did not converge in Linear Least Squares")
    monkeypatch.setattr(nonlinear.np.linalg, "lstsq", fails)
    g = np.array([0.2, 0.1, 0.0, -0.1])
    assert np.array_equal(nonlinear.anderson_step(x, g, list(history), comm), x + g)


@pytest.mark.solid
def test_a_load_that_one_step_does_not_get_over_reaches_the_full_load_by_halving():
    """The slender boom at 0 deg with 300 kg at the tip (w 0.73 m, 6 % below the linear w): one load step
    does not converge on its own tangent (before, a ProblemError: "try more load_steps"); halving the
    step gets there (0.5, 0.75, 1 of the load), to the w of 8 equal steps (each converged without a
    halving) within 1e-8 of w (seen 3e-13); the record says how (steps_taken, halvings, smallest_step)."""
    from reference import nonlinear, solid
    load = solid.case_load(SLENDER, 0.0, 300.0)
    nl = nonlinear.NonlinearSolid(SLENDER, "coarse")
    try:
        adaptive = nl.solve(load)
        equal = nl.solve(load, load_steps=8)
    finally:
        nl.destroy()
    assert adaptive["halvings"] >= 1 and adaptive["steps_taken"] >= 2 and adaptive["smallest_step"] <= 0.5
    assert "converged" not in adaptive and "limit_point" not in adaptive
    assert "halvings" not in equal                     # 8 equal steps, every one converged at once
    assert abs(adaptive["w"] - equal["w"]) <= 1e-8 * abs(equal["w"])
    assert adaptive["w_linear"] == equal["w_linear"]
    assert abs(adaptive["w"] - adaptive["w_linear"]) > 0.03 * abs(adaptive["w_linear"])


@pytest.mark.solid
def test_a_load_past_buckling_is_a_limit_point_finding_and_the_other_cases_are_solved():
    """The slender boom standing at 89 deg with 10 t at its tip: the compressive load is far past the
    buckling load (about 0.107 of it, from the amplification of w), and the smallest load step
    (SMALLEST_STEP, 1/256) does not get beyond 0.066 of it (reference/nonlinear.py: the frozen-tangent
    iteration stops converging short of a buckling load).
    tip_deflections returns that as a finding (converged False, w None, the load factor reached, w there,
    the limit_point message; JSON without NaN), not an error, and solves the case after it (89 deg, no tip
    mass) on the tangent the limit point left as a fresh solid does; the step/tolerance check skips the
    case without a w. A case whose first attempt converges has today's keys only."""
    import json
    from reference import nonlinear, solid
    out = nonlinear.tip_deflections(SLENDER, "coarse", angles_deg=[89.0], tip_masses=[10000.0, 0.0], check=True)
    json.dumps(out, allow_nan=False)
    limit, plain = out["cases"]
    assert limit["converged"] is False and limit["w"] is None and limit["theta"] is None
    assert 0.02 < limit["load_factor"] < 0.2
    assert (limit["load_factor"] * 256).is_integer() and limit["smallest_step"] == nonlinear.SMALLEST_STEP
    assert math.isfinite(limit["w_at_load_factor"]) and math.isfinite(limit["theta_at_load_factor"])
    # bent far more than linearly: past the linear solution at that load factor, the column's amplification
    assert abs(limit["w_at_load_factor"]) > 1.5 * limit["load_factor"] * abs(limit["w_linear"])
    message = limit["limit_point"]
    assert message.startswith("at 89 deg and 10000 kg, the nonlinear solid reached ")
    assert f"{limit['load_factor']:.4g} of the load on level 'coarse'" in message and "1/256" in message
    assert "w_check" not in limit and "w_check" in plain
    assert set(plain) == {"angle_deg", "tip_mass", "w", "w_linear", "iterations", "own_tangent", "theta",
                          "seconds", "w_check", "check_iterations", "check_seconds"}
    assert abs(plain["w_check"] - plain["w"]) < 1e-6 * abs(plain["w"])
    fresh = nonlinear.NonlinearSolid(SLENDER, "coarse")
    try:
        alone = fresh.solve(solid.case_load(SLENDER, math.radians(89.0), 0.0))
    finally:
        fresh.destroy()
    assert abs(plain["w"] - alone["w"]) < 1e-9 * abs(alone["w"]) and plain["w_linear"] == alone["w_linear"]


def test_a_limit_point_is_a_finding_of_the_second_gate_row_not_a_crash():
    """A case where the nonlinear solid found no equilibrium (w None, reference/nonlinear.py) is reported
    with its load factor and fails the row as not verified; the other case is judged by the rule."""
    from verify.studies import second_order
    stopped = {"angle_deg": 75.0, "tip_mass": 900.0, "w": None, "w_linear": -0.2, "load_factor": 0.4, "iterations": 90,
               "limit_point": "the nonlinear solid reached 0.4 of the load on level 'coarse'"}
    level = lambda cells, w: {"cells": [cells, 2, 2], "dofs": 1, "ranks": 1, "wall_time": 1.0, "set_up_seconds": 0.5,
                              "cases": [{"angle_deg": 0.0, "tip_mass": 0.0, "w": w, "w_linear": 0.99 * w,
                                         "iterations": 5}, dict(stopped)]}
    part = {"nonlinear_levels": ["coarse", "paper"], "gated_nodes": 28, "tolerance": 0.01,
            "levels": {"coarse": level(72, -0.1010), "paper": level(144, -0.1004)},
            "ancf": [{"n_nodes": 28, "angle_deg": a, "tip_mass": m, "w_second_order": -0.1002, "w_linear": -0.0992,
              "second_order_seconds": 0.01, "linear_seconds": 0.01}
                     for a, m in ((0.0, 0.0), (75.0, 900.0))]}
    results = {"second_order": part, "campaign": {"tolerance": 0.01}}
    verdict = second_order.judge(results)
    assert len(verdict["rows"]) == 1 and verdict["rows"][0]["passed"]
    [line] = verdict["failing"]
    assert "phi=75 deg m=900 kg: not verified" in line and "0.4 of the load" in line
    assert any("Limit point at 75 deg and 900 kg" in x for x in second_order.report_lines(results, verdict))
