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

from ancf import dynamics, statics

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


@pytest.mark.parametrize("slender, E, scale", CASES)
def test_statics_converges_and_is_sane_or_says_it_is_not(slender, E, scale):
    boom = _boom(slender, E, scale)
    model, finer = assemble(boom, 28), assemble(boom, 56)
    beam = {phi: beam_theory.tip_deflection(boom, phi, "timoshenko", nu=0.0, shear_coefficient=1.0)
            for phi in ANGLES}
    scale_w = max(abs(w) for w in beam.values())      # the boom's deflection: its w when horizontal
    coarse = assemble(boom, 4)
    for phi in ANGLES:
        exact = statics.newton(model, phi)              # Newton must converge on every boom
        statics.newton(coarse, phi)                     # also with few, long elements (worse conditioned)
        warning = statics.small_deformation_warning(model, exact.e, phi)
        if warning is not None:
            assert "not a prediction" in warning
            for method in statics.METHODS.values():        # the others converge or say they did not
                try:
                    method(model, phi)
                except statics.ConvergenceError as err:
                    assert "did not" in str(err)
            continue
        w = exact.tip_deflection
        error = abs(w - beam[phi]) / scale_w
        assert error < 0.01, (phi, w, beam[phi])
        assert abs(statics.newton(finer, phi).tip_deflection - beam[phi]) / scale_w < error
        split = statics.split_iteration(model, phi)
        # an approximation, but an order finer than the element error of N = 28 that it serves
        assert abs(split.tip_deflection - w) / scale_w < 0.1 * error
        part = statics.partitioned_newton(model, phi)
        assert part.tip_deflection == pytest.approx(w, rel=1e-7)
        for method in statics.METHODS.values():
            method(coarse, phi)


def test_the_grid_has_both_kinds_of_boom():
    # the sweep must test the sane results somewhere and the warning somewhere
    kinds = set()
    for slender, E, scale in CASES:
        model = assemble(_boom(slender, E, scale), 10)
        s = statics.newton(model, 0.0)
        kinds.add(statics.small_deformation_warning(model, s.e, 0.0) is None)
    assert kinds == {True, False}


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
    omega = 2 * math.pi * dynamics.natural_frequencies(model, 0.0, 1)[0]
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
