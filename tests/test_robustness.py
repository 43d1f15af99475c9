"""Booms far from the paper's: slenderness L/h from 10 to 300, E from 1e9 to 1e12 Pa, through every
static method and a short luffing run. The solvers' stopping tests must scale with what round-off
allows (ancf.stopping), and a result must either be sane or carry the small-deformation warning.

References: Timoshenko beam theory with the ANCF element's section constants (nu = 0, shear
coefficient 1; reference/beam_theory.py, tests/test_beam_limits.py), which N = 28 meets within its
element error, and N = 56 more closely. Errors are measured against the boom's deflection, its w
when horizontal: upright, w is the small remainder of the axial load and the moment, converging
more slowly (the paper's boom: the N = 28 element error is 0.5 % of w at 0 deg and 2 % of the
moment's w at 90 deg, converged runs), and 1 % of the horizontal w bounds both.
"""
import math

import numpy as np
import pytest

from ancf import dynamics, modes, statics

from problem import luffing
from ancf.assembly import assemble
from problem.boom import PAPER
from reference import beam_theory

SLENDERNESS = (10, 30, 100, 300)
MODULI = (1e9, 1e10, 1e11, 1e12)
ANGLES = tuple(math.radians(a) for a in (0.0, 60.0, 90.0))


def _boom(slender, E, scale=1.0, tip_mass=50.0):
    """The paper's boom with a square section h = L / slender and modulus E, its geometry (L, |A1A2|,
    H) scaled by `scale`; M_B and the tip mass scale with the weight's moment and the boom's mass
    (scale^4 and scale^3 at fixed slenderness), so the load pattern stays the paper's."""
    L = PAPER.length * scale
    return PAPER.with_(length=L, pin_distance=PAPER.pin_distance * scale, hinge_offset=PAPER.hinge_offset * scale,
                       height=L / slender, width=L / slender, youngs_modulus=E,
                       bending_moment=PAPER.bending_moment * scale ** 4, tip_mass=tip_mass * scale ** 3)


# the grid at the paper's size, and one boom of L/h = 300 small enough to stay within small deformation
CASES = [(s, E, 1.0) for s in SLENDERNESS for E in MODULI] + [(300, 1e12, 0.25)]


# Beyond small deformation the model is still eq. 37, solved to round-off by Newton (tol 1e-14): that
# solution is the reference of the other methods there. Their distance from it, in units of the
# horizontal w, is bounded by about 5 times the largest in this sweep (converged runs of 2026-12-17,
# N = 28; both largest at L/h = 300, E = 1e10 Pa, 60 deg): the partitioned Newton, which solves eq. 37
# to its force tolerance 1e-12, 1.2e-7; the split iteration, an approximation (eq. 57), 2.1e-4.
WARNED_PARTITIONED = 1e-6
WARNED_SPLIT = 1e-3


@pytest.mark.parametrize("slender, E, scale", CASES)
def test_statics_converges_and_is_sane_or_says_it_is_not(slender, E, scale):
    boom = _boom(slender, E, scale)
    model, finer = assemble(boom, 28), assemble(boom, 56)
    beam = {phi: beam_theory.tip_deflection(boom, phi, "timoshenko", nu=0.0, shear_coefficient=1.0)
            for phi in ANGLES}
    scale_w = max(abs(w) for w in beam.values())      # the boom's deflection: its w when horizontal
    coarse = assemble(boom, 4)
    for phi in ANGLES:
        exact = statics.static_newton(model, phi)       # Newton must converge on every boom
        few = statics.static_newton(coarse, phi)        # also with few, long elements (worse conditioned)
        warning = statics.small_deformation_warning(model, exact.e, phi)
        if warning is not None:
            assert "not a prediction" in warning
            _converge_to_newton_or_fail_past_buckling(model, phi, exact.tip_deflection, scale_w)
            continue
        w = exact.tip_deflection
        error = abs(w - beam[phi]) / scale_w
        assert error < 0.01, (phi, w, beam[phi])
        # the element converges: N = 4 (its locking) further from the beam than N = 28, N = 56 nearer
        error_few = abs(few.tip_deflection - beam[phi]) / scale_w
        assert abs(statics.static_newton(finer, phi).tip_deflection - beam[phi]) / scale_w < error < error_few
        for m, reference, element_error in ((model, w, error), (coarse, few.tip_deflection, error_few)):
            split = statics.split_iteration(m, phi)
            # an approximation, but an order finer than the element error of the N that it serves
            assert abs(split.tip_deflection - reference) / scale_w < 0.1 * element_error
            part = statics.partitioned_newton(m, phi)
            assert part.tip_deflection == pytest.approx(reference, rel=1e-7)


def _converge_to_newton_or_fail_past_buckling(model, phi, w_newton, scale_w):
    """On a warned boom the split iteration and the partitioned Newton either reach Newton's w within
    their bound (WARNED_SPLIT, WARNED_PARTITIONED) or stop with their ConvergenceError, and that only
    where the axial load exceeds the buckling load (statics.axial_load_ratio > 1; in this sweep
    L/h = 300, E = 1e9 Pa at 90 deg, where both stop)."""
    expected = {statics.split_iteration: (WARNED_SPLIT, "split-iteration: the fixed point of eq. 56 did not settle"),
                statics.partitioned_newton: (WARNED_PARTITIONED, "partitioned-newton did not converge at phi")}
    for method, (bound, message) in expected.items():
        try:
            w = method(model, phi).tip_deflection
        except statics.ConvergenceError as err:
            assert str(err).startswith(message), err
            assert statics.axial_load_ratio(model.boom, phi) > 1.0, err
            continue
        assert abs(w - w_newton) / scale_w < bound, (method.__name__, w, w_newton)


def test_the_warning_is_given_where_beam_theory_puts_w_beyond_small_deformation():
    # At 0 deg the boom carries no axial load (axial_load_ratio is 0), so the warning turns on the
    # deflection alone: it must be given exactly for the booms whose Timoshenko w (reference/
    # beam_theory.py, the element's section constants) exceeds MAX_W_OVER_LENGTH of the length. The
    # sweep needs both kinds, so that the statics test meets both of its branches.
    beyond = []
    for slender, E, scale in CASES:
        boom = _boom(slender, E, scale)
        model = assemble(boom, 28)
        s = statics.static_newton(model, 0.0)
        w_beam = beam_theory.tip_deflection(boom, 0.0, "timoshenko", nu=0.0, shear_coefficient=1.0)
        beyond.append(abs(w_beam) / boom.length > statics.MAX_W_OVER_LENGTH)
        assert (statics.small_deformation_warning(model, s.e, 0.0) is not None) == beyond[-1], (slender, E, scale)
    assert set(beyond) == {True, False}


@pytest.mark.parametrize("slender, E, scale", CASES)
def test_a_short_luffing_run_converges_and_moves_as_an_impulse_allows(slender, E, scale):
    # The start of eq. 65 sets the pin moving at Omega = 0.1 rad/s. Against the rigid boom at phi(t)
    # the tip lags at most by its rigid sweep Omega L t, and an impulsive start of the base makes the
    # first mode swing by Omega L / omega_1 times its tip participation, 1.566 for a cantilever's
    # first mode: |w(t) - w(0)| <= 1.6 Omega L min(t, 1 / omega_1), and at least half of it.
    boom = _boom(slender, E, scale)
    model = assemble(boom, 10)
    t_end = 0.05
    run = dynamics.simulate(model, luffing.PAPER, dt=1e-3, t_end=t_end)
    omega = 2 * math.pi * modes.natural_frequencies(model, 0.0, 1)[0]
    bound = 0.1 * boom.length * min(t_end, 1.0 / omega)
    swing = np.abs(run.tip_deflection - run.tip_deflection[0]).max()
    assert np.all(np.isfinite(run.tip_deflection))
    assert 0.5 * bound < swing < 1.6 * bound
    assert run.constraint_residual.max() < 1e-12 * boom.length


def test_a_stiff_section_that_has_converged_is_not_refused(tmp_path):
    # L/h = 16: the paper's boom with a 0.5 m x 0.5 m section, through the command line
    from tests.cli import run_module
    config, table = tmp_path / "stiff.toml", tmp_path / "table.csv"
    config.write_text("[boom]\nheight = 0.5\nwidth = 0.5\n")
    result = run_module("verify", "table", "--config", str(config), "--csv", str(table),
                        "--angles", "0", "45", "90")
    assert result.returncode == 0, result.stderr
    assert table.is_file() and "did not" not in result.stdout + result.stderr
