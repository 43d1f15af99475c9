"""The dynamic 3D reference (reference/solid_dynamics.py) on the coarse level.

Run: cd /work/main && .venv/bin/python -m pytest tests/test_solid_dynamics.py
"""
import math

import numpy as np
import pytest

from problem import luffing
from problem.boom import Boom, ProblemError
from reference import solid
from reference import modal
from reference import solid_dynamics as sd
from tests.cli import run_job

pytestmark = pytest.mark.solid

PAPER = Boom()


@pytest.fixture(scope="module")
def model():
    """One discrete model of the paper's boom (coarse, rigid arm) shared by the tests."""
    return sd.DynamicSolid(PAPER, "coarse")


def run_dynamics(folder, ranks=None, **keys):
    """python -m reference with a "dynamics" job of `keys` (under mpirun -n ranks if given)."""
    return run_job({"kind": "dynamics", **keys}, folder, ranks=ranks, timeout=600)


def read_csv(path):
    return np.loadtxt(path, delimiter=",", comments="#", skiprows=2)


def test_held_boom_stays_at_its_static_deflection(model):
    """Boom held at phi = 0 from its static equilibrium: w stays at the static reference's value.

    Reference: solid.direct_tip_deflection (reference/solid.py, the same level and supports).
    Solver precision: the start u_0 comes from LU of K, the steps from LU of K + M / (beta dt^2); K
    of this slender boom is ill-conditioned (L / h = 78), so the residual K u_0 - F of the first LU is
    a force at round-off level that the dynamics then sees (seen: 1.3e-8 relative drift of w). The bound
    1e-7 of |w| is 4 orders below the swing of the luffing case (about 1.5 |w|); a wrong load, mass term
    or support would move w by O(1) of the static sag within the first period.
    """
    static = solid.direct_tip_deflection(PAPER, "coarse", 0.0, 0.0)
    result = sd.simulate(PAPER, "coarse", luffing.held(0.0), dt=2e-3, t_end=0.4, model=model)
    assert result.w[0] == pytest.approx(static, rel=1e-9)
    assert np.max(np.abs(result.w - static)) < 1e-7 * abs(static)
    assert np.all(result.solves == 1)        # nothing turns: no fixed-point iteration


def beam_first_in_plane_frequency(boom: Boom) -> float:
    """The first in-plane natural frequency (Hz) of the boom as an Euler-Bernoulli beam: EI v'''' =
    -rho A v_tt on the span (0, a) and the overhang (a, L), v = 0 at A1 and at the pin A2 (slope and
    moment continuous there), a free tip, and at A1 the rigid arm: a rotation theta(0) of the section
    pulls the span's end along the axis by H theta(0), which the pin at A2 resists with the axial force
    EA H theta(0) / a, a moment H times that at A1: a rotational spring k = EA H^2 / a, EI v''(0) =
    k v'(0) (the force method's compatibility of docs/beam_theory.md, step 3, without shear; the
    span's axial inertia left out, its axial modes being far above). With v = c1 cos bx + c2 sin bx +
    c3 cosh bx + c4 sinh bx on each part the eight conditions are a homogeneous system; its first root
    b gives omega = b^2 sqrt(EI / (rho A))."""
    from scipy.optimize import brentq
    E, I, A = boom.youngs_modulus, boom.second_moment, boom.area
    a, c = boom.pin_distance, boom.length - boom.pin_distance
    spring = E * A * boom.hinge_offset ** 2 / a

    def rows(b, x):          # v, v', v'', v''' of the four functions at x
        C, S, Ch, Sh = math.cos(b * x), math.sin(b * x), math.cosh(b * x), math.sinh(b * x)
        return np.array([[C, S, Ch, Sh], [-b * S, b * C, b * Sh, b * Ch],
                         [-b ** 2 * C, -b ** 2 * S, b ** 2 * Ch, b ** 2 * Sh],
                         [b ** 3 * S, -b ** 3 * C, b ** 3 * Sh, b ** 3 * Ch]])

    def det(b):
        start, pin, tip = rows(b, 0.0), rows(b, a), rows(b, c)
        M = np.zeros((8, 8))
        M[0, :4] = start[0]                                       # v(0) = 0
        M[1, :4] = E * I * start[2] - spring * start[1]            # EI v''(0) = k v'(0)
        M[2, :4] = pin[0]                                         # v(a-) = 0
        M[3, 4:] = start[0]                                       # v(a+) = 0
        M[4, :4], M[4, 4:] = pin[1], -start[1]                    # slope continuous at A2
        M[5, :4], M[5, 4:] = pin[2], -start[2]                    # moment continuous at A2
        M[6, 4:], M[7, 4:] = tip[2], tip[3]                       # free tip: no moment, no shear
        return np.linalg.det(M / np.abs(M).max(axis=1, keepdims=True))

    grid = np.linspace(0.2, 6.0, 600) / boom.length
    values = [det(b) for b in grid]
    first = next(i for i in range(len(grid) - 1) if values[i] * values[i + 1] < 0)
    b = brentq(det, grid[first], grid[first + 1], xtol=1e-14)
    return b * b * math.sqrt(E * I / (boom.density * A)) / (2 * math.pi)


def test_free_vibration_at_the_first_in_plane_frequency(model):
    """Gravity released from the static sag (boom held at phi = 0): w oscillates about the deflection
    under M_B alone at the solid's first in-plane natural frequency from SLEPc (natural_frequencies),
    within 1 %. Newmark's own period error, (omega dt)^2 / 12 = 2e-4 at dt = 4 ms, is far below that;
    the crossings are timed by linear interpolation (error O(dt^2) as well).

    That frequency against the Euler-Bernoulli beam's (beam_first_in_plane_frequency), within 0.2 %:
    what the beam leaves out, shear and rotary inertia, lowers it by Timoshenko's 1/2 (b r)^2
    (1 + E / (kappa G)) = 1.5e-4 here (r = h / sqrt(12)); besides, the solid's supports hold its
    sections in the mean where the beam's hold a point of the axis, and the mesh is the coarse one.
    0.2 % is 2.5 times below the dynamic gate's 0.5 % on this frequency: a solid off by what the gate
    would see fails here."""
    light = PAPER.with_(gravity=0.0)
    free = sd.DynamicSolid(light, "coarse")
    result = sd.simulate(light, "coarse", luffing.held(0.0), dt=4e-3, t_end=2.6, start_loads=PAPER,
                         model=free)
    w_eq = free.tip_deflection(free.static_state(0.0).u)
    x = result.w - w_eq
    assert abs(x[0]) > 0.5 * abs(result.w[0])                 # the sag is mostly gravity
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    crossings = result.t[up] - x[up] * (result.t[up + 1] - result.t[up]) / (x[up + 1] - x[up])
    assert len(crossings) >= 5
    f_dynamic = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    modes = modal.natural_frequencies(light, "coarse", 4)
    f_slepc = min(f for f, kind in modes if kind == "in-plane")
    assert abs(f_dynamic - f_slepc) / f_slepc < 1e-2
    f_beam = beam_first_in_plane_frequency(light)
    assert abs(f_slepc - f_beam) / f_beam < 2e-3, (f_slepc, f_beam)


def test_natural_frequencies_and_tip_mass(model):
    """In-plane first mode close to the ANCF model's (2.037 Hz at 0 kg, 1.720 Hz at 50 kg; ANCF N = 28,
    ancf.modes.natural_modes), within 2 % (the ANCF elastic law has mu = 0; statics differ by 0.5 %).
    Out of plane the solid is a cantilever clamped at A1 (the rigid arm lets the A1 face turn about
    e_z only, and the A2 pin holds u_x, u_y, not u_z): Euler-Bernoulli 1.8751^2 / (2 pi L^2)
    sqrt(E I_y / (rho A)) = 1.376 Hz, within 0.5 % (shear and rotary inertia: below 0.1 % at L / w = 78)."""
    b = PAPER
    fo = 1.8751 ** 2 / (2 * math.pi * b.length ** 2) * math.sqrt(
        b.youngs_modulus * b.height * b.width ** 3 / 12 / (b.density * b.area))
    modes = modal.natural_frequencies(b, "coarse", 2)
    inplane = [f for f, k in modes if k == "in-plane"]
    outplane = [f for f, k in modes if k == "out-of-plane"]
    assert inplane and abs(inplane[0] - 2.037) / 2.037 < 2e-2
    assert outplane and abs(outplane[0] - fo) / fo < 5e-3
    heavy = modal.natural_frequencies(b.with_(tip_mass=50.0), "coarse", 2)
    f50 = min(f for f, k in heavy if k == "in-plane")
    assert abs(f50 - 1.720) / 1.720 < 2e-2 and f50 < inplane[0]


def test_impulse_at_start(model):
    """The jump of phi_dot at t = 0: relative velocity -Delta Omega x (X - O + u) away from the
    supports (the boom keeps its absolute velocity, zero), no mean velocity of the A2 section, and the
    A1 face turning rigidly about O (the arm). Expected values: the rigid-body field itself.
    Away from the pin the M-projection's correction decays like the inverse of the consistent mass
    matrix (geometrically per node), so 0.5 m from A2 it is below 1e-6 of the rigid velocity."""
    jump = luffing.PAPER(0.0, after=True)[1] - luffing.PAPER(0.0)[1]
    state = model.static_state(0.0)
    dv = model.impulse(state, jump)
    rigid = -jump * (model.Jr + model.cross_ez(state.u))
    b = PAPER
    # points with z >= 0: the model is the symmetric half (reference/solid.py, Model(half=True))
    far = np.array([[0.9, 0.0, 0.0], [b.pin_distance - 0.5, 0.03, 0.02], [b.pin_distance + 0.5, 0.0, 0.0],
                    [4.8, -0.05, 0.0], [b.length, 0.0, 0.0], [b.length, 0.05, 0.05]])
    scale = abs(jump) * b.length
    err = model.point_values(dv - rigid, far)
    assert np.max(np.abs(err)) < 1e-6 * scale
    tip = model.point_values(dv, far[4:5])[0]
    assert tip[1] == pytest.approx(-jump * b.length, rel=2e-2)      # 0.78 m/s down, u_x(tip) small
    ops = model.mass_operator
    pin_scale = abs(jump) * math.hypot(b.pin_distance, b.hinge_offset)
    model.s_vec.array[:] = dv
    for G in ops.G:                                     # the mean relative velocity of A2 is zero
        assert abs(G.dot(model.s_vec)) < 1e-10 * pin_scale
    face = np.array([[0.0, -0.05, 0.05], [0.0, 0.0, 0.0], [0.0, 0.05, 0.03]])
    vf = model.point_values(dv, face)
    alpha = -vf[:, 0] / (face[:, 1] + b.hinge_offset)               # u_t = alpha e_z x (X - O) on A1
    assert np.ptp(alpha) < 1e-9 * abs(jump) and np.max(np.abs(vf[:, 1:])) < 1e-9 * scale
    assert alpha[0] == pytest.approx(-jump, rel=1e-3)
    # the smoothed profile starts without a jump: no impulse, accelerations still consistent
    assert np.max(np.abs(model.restart(state, luffing.SMOOTHED).v)) == 0.0


@pytest.fixture(scope="module")
def short_runs(model):
    """1 s of the paper's profile at dt = 2 ms: the solid (coarse) and ANCF with N = 28."""
    from ancf import dynamics
    from ancf.assembly import assemble
    dt, t_end = 2e-3, 1.0
    ancf = dynamics.simulate(assemble(PAPER, 28), luffing.PAPER, dt, t_end)
    solid_run = sd.simulate(PAPER, "coarse", "paper", dt=dt, t_end=t_end, model=model)
    return solid_run, ancf


def test_short_luffing_run_against_ancf(short_runs):
    """w(t) of the solid (coarse) against ANCF N = 28 (ancf.dynamics) over 1 s of the paper's profile.

    Tolerance 3 % of the swing (max - min of w, about 140 mm). Budget: the static offset between the
    models, 0.52 % of the sag (solid coarse -91.010 mm, reports/out/solid-paper.txt; ANCF N = 28
    -90.537 mm, reports/ancf_static_table.csv), i.e. 0.35 % of the swing; the same stiffness gap in the
    dynamic amplitude (about 0.5 % of the 70 mm amplitude, 0.25 % of the swing); the first in-plane
    frequencies (2.031 Hz solid coarse, 2.037 Hz ANCF) differ by 0.3 %, a phase drift of
    2 pi 2 Hz 0.003 t = 0.04 rad after 1 s, 2 % of the swing at most; the coarse mesh's own error
    (0.01 % in statics). A wrong sign or size of the impulse or of the Euler/centrifugal load changes w
    by tens of percent of the swing within the first half period.
    """
    solid_run, ancf = short_runs
    assert np.allclose(solid_run.t, ancf.t, atol=1e-12)
    swing = np.ptp(ancf.tip_deflection)
    assert swing > 0.1
    diff = np.abs(solid_run.w - ancf.tip_deflection)
    assert np.max(diff) < 3e-2 * swing
    assert solid_run.w[0] == pytest.approx(solid.direct_tip_deflection(PAPER, "coarse", 0.0, 0.0), rel=1e-9)


def test_support_realizations_agree_in_dynamics(short_runs):
    """The meshed 1000 E arm with line pins ("stiff-arm") against the exact rigid arm (the default):
    w(t) over 0.5 s of the paper's profile within 0.1 % of the swing (BENCHMARK.md sec. 6 asks 0.1 % of
    a support's realization; seen 0.03 %). Reference: the rigid-arm run of `short_runs`."""
    rigid = short_runs[0]
    stiff = sd.simulate(PAPER, "coarse", "paper", dt=2e-3, t_end=0.5, support="stiff-arm")
    n = stiff.t.size
    assert np.allclose(stiff.t, rigid.t[:n])
    assert np.max(np.abs(stiff.w - rigid.w[:n])) < 1e-3 * np.ptp(rigid.w[:n])


def test_fixed_point_is_converged(model):
    """One more solve per step changes w by far less than its solver precision (1e-9 relative):
    the default tolerance leaves the fixed point converged. Reference: the same run with tol 1e-15 L."""
    default = sd.simulate(PAPER, "coarse", "paper", dt=2e-3, t_end=0.2, model=model)
    tight = sd.simulate(PAPER, "coarse", "paper", dt=2e-3, t_end=0.2, model=model, tol=1e-15 * PAPER.length)
    assert tight.solves.sum() > default.solves.sum()
    assert np.max(np.abs(default.w - tight.w)) < 1e-9 * np.max(np.abs(tight.w))


def test_cli_serial_and_two_ranks_agree(tmp_path, short_runs):
    """The CLI under mpirun -n 2 writes the serial w(t) to solver precision (LU in another ordering:
    1e-7 of |w|, the bound of tests/test_solid.py::test_serial_equals_two_ranks)."""
    out = tmp_path / "two.csv"
    result = run_dynamics(tmp_path, ranks=2, level="coarse", profile="paper", dt=2e-3, t_end=0.1, csv=str(out),
                          output=str(tmp_path / "two.json"))
    assert result.returncode == 0, result.stderr
    assert "2 rank(s)" in result.stdout and result.stdout.count("solid dynamics:") == 1
    data = read_csv(out)
    serial = short_runs[0]
    n = data.shape[0]
    assert n == 51 and np.allclose(data[:, 0], serial.t[:n])
    assert np.max(np.abs(data[:, 2] - serial.w[:n])) < 1e-7 * np.max(np.abs(serial.w[:n]))
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("keys, words", [
    ({"level": "nope"}, "valid levels are coarse, paper, fine"),
    ({"profile": "jerky"}, "valid profiles are paper, smoothed"),
    ({"dt": 0}, "dt: must be a positive number"),
    ({"t_end": -1}, "t_end: must be a positive number"),
    ({"dt": "abc"}, "dt: must be a finite number"),
    ({"boom": {"tip_mass": -5}}, "tip_mass must be zero or positive"),
])
def test_bad_input_gives_a_clear_one_line_error(tmp_path, keys, words):
    result = run_dynamics(tmp_path, **keys)
    assert result.returncode == 2
    lines = [ln for ln in result.stderr.splitlines() if not ln.startswith("INFO")]
    assert len(lines) == 1 and words in lines[0], result.stderr


def test_bad_arguments_of_simulate(model):
    for kwargs, words in (({"profile": "nope"}, "valid profiles"), ({"dt": 0.0}, "dt: must be"),
                          ({"t_end": float("nan")}, "t_end: must be")):
        with pytest.raises(ProblemError, match=words):
            sd.simulate(PAPER, "coarse", **{"profile": "paper", **kwargs}, model=model)
