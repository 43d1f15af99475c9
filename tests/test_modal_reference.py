"""The modal dynamic reference (reference/modal.py, reference/modal_response.py, verify/studies/dynamics.py).

Run: cd /work/main && .venv/bin/python -m pytest tests/test_modal_reference.py
"""
import dataclasses
import math
import re

import numpy as np
import pytest

from problem import luffing
from problem.boom import Boom
from reference import solid
from reference.modal import ModalModel
from reference.modal_response import mode_bounds, tip_history, truncation_bound
from tests.cli import run_job
from verify import ancf_cases, solid_process
from verify.studies import dynamics as dynamic_part
from verify.config import CampaignError

pytestmark = pytest.mark.solid

PAPER = Boom()


@pytest.fixture(scope="module")
def coarse():
    """The coarse level's modal model (0 kg) and its data with 40 modes."""
    model = ModalModel(PAPER, "coarse")
    return model, model.modal_data(40)


def test_supported_solve_is_symmetric(coarse):
    """a . K_s^{-1} b = b . K_s^{-1} a: what turns the tip functional into a load (reference/supports.py).
    Random loads on every dof, the A1 face and the A2 section included; round-off of LU is ~1e-12."""
    model, _ = coarse
    rng = np.random.default_rng(1)
    a, b = rng.standard_normal((2, model.n_local))
    lhs, rhs = a @ model.static_response(b), b @ model.static_response(a)
    assert abs(lhs - rhs) < 1e-9 * abs(lhs)


def test_tip_functional_is_the_point_value(coarse):
    """c . u is u_y at (L, 0, 0) (Model.tip_deflection, dolfinx's point evaluation) for a static solution."""
    model, _ = coarse
    u = model.static_response(model.loads["gravity_y"])
    from dolfinx import fem

    from reference import fenicsx
    f = fem.Function(model.model.V)
    fenicsx.petsc_vector(f).array[:] = u
    f.x.scatter_forward()
    assert model.tip_deflection(u) == pytest.approx(model.model.tip_deflection(f), rel=1e-12)


@pytest.mark.parametrize("K", [2, 40])
def test_start_is_the_static_reference_for_any_mode_count(coarse, K):
    """At rest the static correction makes w exact whatever K: w(0) = the static solid at phi = 0
    (reference/solid.direct_tip_deflection, one direct solve of the same level and supports)."""
    _, data = coarse
    w0 = tip_history(data, luffing.PAPER, np.array([0.0]), K)[0]
    assert w0 == pytest.approx(solid.direct_tip_deflection(PAPER, "coarse", 0.0, 0.0), rel=1e-9)


def test_held_boom_stays_static(coarse):
    """Held at phi = 0 from its static state, the modal boom does not move (closed form: x = x_p)."""
    _, data = coarse
    t = np.linspace(0.0, 2.0, 401)
    w = tip_history(data, luffing.held(0.0), t)
    assert np.max(np.abs(w - w[0])) < 1e-12 * abs(w[0])


def test_modes_are_orthonormal_and_couplings_have_their_symmetry(coarse):
    """Phi^T M J Phi is skew (J is e_z x, M = M_1 (x) I_3), Phi^T M P Phi symmetric with entries <= 1."""
    _, data = coarse
    G, Pm = np.array(data["G"]), np.array(data["Pm"])
    assert np.max(np.abs(G + G.T)) < 1e-10 * np.max(np.abs(G))
    assert np.max(np.abs(Pm - Pm.T)) < 1e-10 and np.max(np.abs(Pm)) <= 1.0 + 1e-10
    assert np.all(np.diff(data["omega"]) >= 0)


@pytest.mark.parametrize("profile", ["paper", "smoothed"])
def test_closed_form_agrees_with_dop853(coarse, profile):
    """The closed form (expm between breaks, impulses exact) against scipy's DOP853 at rtol 1e-10 over
    1.2 s (the start, a ramp of the smoothed profile): within 1e-6 of the swing."""
    _, data = coarse
    t = np.arange(0, 1201) * 1e-3
    a = tip_history(data, luffing.PROFILES[profile], t, 12)
    b = tip_history(data, luffing.PROFILES[profile], t, 12, integrator="dop853", rtol=1e-10)
    assert np.max(np.abs(a - b)) < 1e-6 * (a.max() - a.min())


def test_newmark_solid_converges_to_the_modal_reference(coarse):
    """The cross-check of issue 9: the Newmark solid (reference/solid_dynamics.py, the same level and
    supports) over 0.5 s of the paper profile at dt = 2, 1, 0.5 ms approaches the modal reference
    (40 modes). Newmark's trapezoidal rule is second order for smooth motion, first order across the
    impulses (the restart); the modes above ~30 Hz that the impulse excites are dephased by its period
    error (omega dt)^2 / 12, so the full gap falls slowly, the gap below 30 Hz at order 1 or better (the
    test prints both gaps at each dt)."""
    from reference import solid_dynamics as sd
    _, data = coarse
    model = sd.DynamicSolid(PAPER, "coarse")

    def low(t, x, cutoff=30.0):
        trend = np.linspace(x[0], x[-1], x.size)
        X = np.fft.rfft(x - trend)
        X[np.fft.rfftfreq(x.size, t[1] - t[0]) > cutoff] = 0.0
        return np.fft.irfft(X, x.size) + trend

    full, filtered = [], []
    for dt in (2e-3, 1e-3, 5e-4):
        r = sd.simulate(PAPER, "coarse", "paper", dt=dt, t_end=0.5, model=model)
        gap = r.w - tip_history(data, luffing.PAPER, r.t)
        full.append(np.max(np.abs(gap)))
        filtered.append(np.max(np.abs(low(r.t, gap))))
        print(f"dt = {dt:g} s: max gap {1e3 * full[-1]:.4f} mm, below 30 Hz {1e3 * filtered[-1]:.4f} mm")
    order = 0.5 * np.log2(filtered[0] / filtered[2])         # observed over dt = 2 -> 0.5 ms
    assert full[0] > full[1] > full[2]
    assert filtered[0] > filtered[1] > filtered[2]
    assert order > 0.8, order
    assert filtered[-1] < 1e-3 * 0.16          # below 0.1 % of the swing (0.16 m) at the finest dt


@pytest.mark.parametrize("profile", ["paper", "smoothed"])
def test_truncation_bound_bounds_what_the_left_out_modes_change(coarse, profile):
    """docs/modal_truncation.md: w with n modes differs from w with 4 n by at most the bound of modes n + 1 .. 4 n
    (the couplings G, Pm that the bound drops are of order phi' / omega: 1e-6 of the swing, a thousandth of the
    reference's own-error target, is allowed for them)."""
    _, data = coarse
    prof = luffing.PROFILES[profile]
    t = np.linspace(0.0, 6.0, 1201)
    bounds = mode_bounds(data, prof, 6.0)
    w = tip_history(data, prof, t, 8)                   # the swing, for the couplings' allowance
    swing = w.max() - w.min()
    for n in (4, 8):
        gap = np.max(np.abs(tip_history(data, prof, t, n) - tip_history(data, prof, t, 4 * n)))
        assert gap <= bounds[n:4 * n].sum() + 1e-6 * swing, (n, gap, bounds[n:4 * n].sum())


def test_truncation_bound_falls_as_the_profiles_spectrum_says(coarse):
    """The velocity jumps excite every mode (terms in 1 / omega), the smoothed profile's ramps fall as 1 / omega^3:
    from modes 4-8 to modes 20-40 (omega up about 10x), the paper's bound falls less than 100x, the smoothed one's
    more than 100x; and the extrapolated rest is below what the record holds beyond 20 modes."""
    _, data = coarse
    paper = mode_bounds(data, luffing.PAPER, 8.0)
    smoothed = mode_bounds(data, luffing.SMOOTHED, 8.0)
    assert paper[4:8].sum() / paper[20:40].sum() < 100 < smoothed[4:8].sum() / smoothed[20:40].sum()
    within, beyond = truncation_bound(paper, 20)
    assert within == pytest.approx(paper[20:].sum()) and 0 < beyond < within


def test_modes_come_from_the_boom(coarse):
    """choose_modes: 4 K is the fewest modes whose bound is at most the target, K at least MIN_K; a set K stays."""
    _, data = coarse
    probe = {"level": "coarse", "count": data["count"], "masses": {"0": data}}
    d = dynamic_part.DynamicCampaign(node_counts=(28,), tip_masses=(0.0,), profiles=("paper",), dt=1e-3, t_end=8.0,
                                     compared_nodes=(28,), levels=("coarse",), truncation_target=1e-3)
    choice = dynamic_part.choose_modes(d, probe)
    case = choice["cases"][0]
    bounds = mode_bounds(data, luffing.PAPER, 8.0)
    need = case["needed"]
    assert sum(truncation_bound(bounds, need)) <= 1e-3 * case["swing"] < sum(truncation_bound(bounds, need - 1))
    assert choice["rule"] == "auto" and choice["K"] == max(dynamic_part.MIN_K, math.ceil(need / 4))
    tighter = dynamic_part.choose_modes(dataclasses.replace(d, truncation_target=1e-5), probe)
    assert tighter["K"] >= choice["K"]
    assert dynamic_part.choose_modes(dataclasses.replace(d, modes=3), probe)["K"] == 3


def test_modal_job_refuses_bad_input(tmp_path):
    out = run_job({"kind": "modal", "level": "nowhere"}, tmp_path, timeout=120)
    assert out.returncode == 2 and "unknown mesh level 'nowhere'" in out.stderr
    out = run_job({"kind": "modal", "tip_masses": [-3]}, tmp_path, timeout=120)
    assert out.returncode == 2 and "tip_masses: a tip mass must be zero or positive" in out.stderr


@pytest.mark.parametrize("table, message", [
    ({"solid_levels": ["coarse"]}, "dynamic.solid_levels is not a setting"),
    ({"levels": ["paper", "paper"]}, "coarse to fine without repeats"),
    ({"levels": ["fine", "paper"]}, "coarse to fine without repeats"),
    ({"levels": ["paper"], "modes": 1}, r'dynamic.modes \("auto".*must be a whole number from 2'),
    ({"levels": ["paper"], "modes": "many"}, r'dynamic.modes \("auto".*must be a whole number from 2'),
    ({"levels": ["nowhere"]}, "unknown mesh level 'nowhere'"),
    ({"levels": "paper"}, "must be a list of mesh levels"),
])
def test_bad_dynamic_reference_settings_are_explained(table, message):
    with pytest.raises(CampaignError, match=message):
        dynamic_part.load_dynamic(table, "test.toml")


# --- The dynamic CI gate: N = 28 against the modal reference on the paper level ---------------------

@pytest.fixture(scope="module")
def gate_reference(quick_report):
    """The quick campaign's modal reference (the paper level with 32 modes, the coarse with 8; 0 kg,
    paper profile, 6 s: start, luffing, braking) and its dynamic settings (tests/conftest.py runs the
    campaign once a session)."""
    campaign, results, _ = quick_report
    d = campaign.dynamic
    assert (d.levels, d.modes, d.t_end, d.profiles, d.tip_masses) == (("coarse", "paper"), 8, 6.0, ("paper",), (0.0,))
    return d, results["dynamic"]["runs"]["solid"][0]


def _gate(d, ref, boom):
    from verify.studies.dynamics import DYNAMIC_TOLERANCES
    from verify.studies.dynamics import judge as dynamic_verdict
    run = ancf_cases.dynamic_run(boom, 28, "paper", d.dt, d.t_end)
    dyn = {"runs": {"ancf": [{"n_nodes": 28, "tip_mass": 0.0, "profile": "paper", **run}], "solid": [ref]}}
    results = {"campaign": {"gated_nodes": 28, "dynamic_tolerances": DYNAMIC_TOLERANCES,
                            "reference_error_target": 0.001}, "dynamic": dyn}
    verdict = dynamic_verdict(results)
    return verdict["passed"], verdict["failing"]


@pytest.mark.solid
def test_dynamic_gate_passes_for_28_nodes(gate_reference):
    passed, failing = _gate(*gate_reference, PAPER)
    assert passed, failing


@pytest.mark.solid
@pytest.mark.parametrize("factor", [1.02, 0.98])
def test_dynamic_gate_fails_for_a_perturbed_stiffness(gate_reference, factor):
    """E off by 2 % moves the first frequency by 1 %: the gate must say so."""
    passed, failing = _gate(*gate_reference, PAPER.with_(youngs_modulus=factor * PAPER.youngs_modulus))
    assert not passed and any("frequency" in f for f in failing)


def test_half_model_gives_the_full_models_statics():
    """The symmetric half (z >= 0, u_z = 0 on z = 0) against the whole section, coarse level, one case
    with every load (30 deg, 50 kg, M_B). The discrete problems are equivalent; what differs is LU
    round-off in another ordering of an ill-conditioned K (L / h = 78): seen 8e-9 (coarse) and 4e-8
    (paper) relative. Bound 1e-7, two decades below the static reference's own error estimate."""
    load = solid.case_load(PAPER, math.radians(30.0), 50.0)
    half = solid.StaticSolver(PAPER, "coarse", "rigid-arm", half=True)
    full = solid.StaticSolver(PAPER, "coarse", "rigid-arm", half=False)
    assert half.model.dofs < 0.7 * full.model.dofs
    assert half.response(load) == pytest.approx(full.response(load), rel=1e-7)


@pytest.mark.mpi
def test_modal_reference_serial_and_two_ranks_agree():
    """[reference] ranks: the modal data on 2 MPI ranks (a "modal" job of python -m reference under
    mpirun, as the campaign runs it) give the serial w(t) to round-off (coarse level, 10 modes, 0 kg,
    the paper profile over 2 s). Ranks change MUMPS's ordering, and its dynamic scheduling of the parallel
    factorization follows the machine's load, so the 2-rank round-off varies from run to run: K's
    conditioning (L / h = 78) turns eps into relative changes of the frequencies of order 1e-9.
    Bound: 1e-7 of the swing, still far below any modelling change (a mesh level or a support
    realization moves w by 1e-5 to 1e-3 of itself)."""
    records = {ranks: solid_process.modal_units(PAPER, "coarse", [0.0], 10, solid_process.Launch(ranks),
                                                     progress=print)["masses"]["0"]
               for ranks in (1, 2)}
    assert records[2]["ranks"] == 2
    t = np.arange(0, 2001) * 1e-3
    w1, w2 = (tip_history(records[r], luffing.PAPER, t) for r in (1, 2))
    print(f"serial against 2 ranks: max |dw| = {np.max(np.abs(w1 - w2)):.2e} m, swing {w1.max() - w1.min():.4f} m")
    assert np.max(np.abs(w1 - w2)) < 1e-7 * (w1.max() - w1.min())


def test_lanczos_agrees_with_slepc_and_the_mass_parts_with_one_form(coarse):
    """ModalModel.lanczos (the default) against SLEPc's Krylov-Schur with its Ritz step (the method
    before it) for 0 and 50 kg; M = M_0 + m M_tip against mass_ufl assembled as one form."""
    from dolfinx import fem

    from reference import fenicsx
    from reference.modal import mass_ufl
    model = ModalModel(PAPER, "coarse")
    for m in (0.0, 50.0):
        model.set_tip_mass(m)
        one = fenicsx.assemble_matrix(fem.form(mass_ufl(model.model)))
        x = np.random.default_rng(2).standard_normal(model.n_local)
        summed = model.mass_times(x)
        assert np.allclose(summed, model._times(one, x), rtol=0, atol=1e-13 * np.abs(summed).max())
        one.destroy()
        w1, P1 = model.modes(24)
        w2, P2 = model.modes(24, method="slepc")
        assert np.max(np.abs(w1 / w2 - 1)) < 1e-10
        sign = np.sign(np.sum(P1 * model.mass_block(P2), axis=0))
        tip1, tip2 = model.c.array_r @ P1, sign * (model.c.array_r @ P2)
        assert np.max(np.abs(tip1 - tip2)) < 1e-8 * np.max(np.abs(tip1))
        # no restarts, no basis much larger than the modes: block Lanczos of modal.LANCZOS_BLOCK columns
        # applies T about 3 times per mode (1 column: about 2; the basis's cap is 12 per mode)
        assert model.last_applications < 4 * 24


# --- Block Lanczos's thick restart (issue 30): a full basis restarts on its best Ritz vectors -------

BOX = Boom(length=12, height=0.5, width=0.3, section="box", web_thickness=0.006, flange_thickness=0.01,
           pin_distance=3, hinge_offset=0.5, bending_moment=5000)


def _orthonormality(model, Phi):
    return np.max(np.abs(model._gram(Phi, model.mass_block(Phi)) - np.eye(Phi.shape[1])))


@pytest.mark.parametrize("max_columns", [28, 36])
def test_thick_restarts_give_the_unrestarted_modes(coarse, max_columns):
    """24 modes of the coarse level with a basis of 28 or 36 vectors (the unrestarted run needs 50):
    the restarted Ritz values are the unrestarted ones to 1e-9 (seen 1e-12), the modes M-orthonormal,
    their tip values the same (up to sign)."""
    model, _ = coarse
    mu0, P0, _ = model.lanczos(24)
    assert model.last_restarts == 0
    mu, P, solves = model.lanczos(24, max_columns=max_columns)
    assert model.last_restarts >= 2 and solves == model.last_applications
    assert np.max(np.abs(mu / mu0 - 1)) < 1e-9
    assert _orthonormality(model, P) < 1e-12
    tip0, tip = model.c.array_r @ P0, model.c.array_r @ P
    assert np.max(np.abs(np.abs(tip) - np.abs(tip0))) < 1e-7 * np.max(np.abs(tip0))


def test_thick_restarts_converge_where_the_old_basis_ran_out(coarse):
    """40 modes in a basis of 52 vectors: Lanczos without restarts needs 76 and gave up at the cap
    ("not converged with 52 vectors"); restarted it converges in about as many solves, to the 40
    frequencies of the modal data (unrestarted) within 1e-9."""
    model, data = coarse
    mu, P, solves = model.lanczos(40, max_columns=52)
    assert model.last_restarts >= 1 and solves < 2 * 76
    assert np.max(np.abs(1.0 / np.sqrt(mu) / np.array(data["omega"]) - 1)) < 1e-9
    assert _orthonormality(model, P) < 1e-12


def test_thick_restarts_converge_on_a_thin_walled_box():
    """The box of 6 and 10 mm walls (coarse level): 8 modes take 108 solves without restarts; in a
    basis of 16 vectors, 20 restarts and about as many solves (112). Its computed solve is M-asymmetric
    to ~1e-9 (K's round-off), so the restarted Ritz vectors' rows of A are the Lanczos relation's
    (ModalModel.lanczos): with the computed products they stalled near 1e-10 and never converged.
    The true residuals (a fresh solve) and SLEPc's frequencies agree to that floor."""
    model = ModalModel(BOX, "coarse")
    mu, P, solves = model.lanczos(8, max_columns=16)
    assert model.last_restarts >= 5 and solves < 200
    assert _orthonormality(model, P) < 1e-12
    MP = model.mass_block(P)
    R = model.stiffness.solve_block(MP) - P * mu
    residual = np.sqrt(model.comm.allreduce(np.einsum("ij,ij->j", R, model.mass_block(R)))) / mu
    assert np.max(residual) < 1e-6, residual
    omega, _ = model.modes(8, method="slepc")
    assert np.max(np.abs(1.0 / np.sqrt(mu) / omega - 1)) < 1e-8


@pytest.mark.parametrize("options, reason", [
    ({"max_columns": 28, "max_restarts": 1}, r"the bound of 1 restart\)"),
    ({"max_columns": 24}, "a basis of 24 vectors leaves no room to restart"),
])
def test_lanczos_that_gives_up_names_the_level_and_the_converged_modes(coarse, options, reason):
    """After max_restarts restarts, or with no room past `count` in the basis, the error says how many
    of the modes of which level converged, after how many solves and restarts, and the worst residuals."""
    from problem.boom import ProblemError
    model, _ = coarse
    with pytest.raises(ProblemError) as caught:
        model.lanczos(24, **options)
    message = str(caught.value)
    found = re.match(r"block Lanczos: (\d+) of 24 modes of level 'coarse' converged after \d+ solves and \d+ "
                     r"restarts? \(", message)
    assert found and int(found.group(1)) < 24, message
    assert re.search(reason, message) and "the largest residuals" in message and "(mode " in message, message
