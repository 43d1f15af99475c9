"""The public API (ancf/api.py, reference/api.py); the README's example of it: tests/test_readme.py."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ancf
import reference
from problem.boom import PAPER, ProblemError
from reference import beam_theory

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 60.0])
def test_static_deflection_of_the_assumed_shear_element_is_timoshenkos(angle_deg):
    """The assumed-shear element converges to Timoshenko's beam (nu = 0.3, Cowper's k) at order 1: 0.0087 % off at
    N = 28 (docs/assumed_shear.md); within 0.02 % here, in tip deflection, at each angle with 50 kg."""
    boom = PAPER.with_(tip_mass=50.0)
    w = ancf.static_deflection(boom, angle_deg, nodes=28, element="assumed-shear")
    assert w == pytest.approx(reference.beam_deflection(boom, angle_deg, "timoshenko"), rel=2e-4)


def test_static_deflection_by_the_papers_split_iteration_is_newtons():
    """The paper's split iteration (section 2.5) truncates Newton's equations: 5e-8 to 9e-7 relative over the
    paper's table (the campaign's split-iteration study)."""
    newton = ancf.static_deflection(PAPER, 45.0)
    assert ancf.static_deflection(PAPER, 45.0, method="split-iteration") == pytest.approx(newton, rel=1e-6)
    assert ancf.static_deflection(PAPER, 45.0, method="partitioned-newton") == pytest.approx(newton, rel=1e-9)


def test_luffing_starts_at_rest_and_swings():
    """A luffing run starts from the static state at phi(0) (the static deflection at 0 deg) and moves."""
    run = ancf.luffing(PAPER, nodes=10, profile="paper", dt=2e-3, t_end=3.0)
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(3.0)
    assert run.tip_deflection[0] == pytest.approx(ancf.static_deflection(PAPER, 0.0, nodes=10), rel=1e-9)
    assert np.ptp(run.tip_deflection) > 1e-3                   # a swing of millimetres, not rest
    assert run.phi[-1] > run.phi[0]


def test_first_in_plane_frequency_is_timoshenkos():
    """The assumed-shear element at N = 28 against Timoshenko's converged frame model: one of the first three
    frequencies (in and out of the plane) within 0.05 % of the beam's first in-plane one."""
    f = ancf.natural_frequencies(PAPER, nodes=28, count=3, element="assumed-shear")
    f_beam = beam_theory.natural_frequencies(PAPER, "timoshenko", 1)[0]
    assert np.all(np.diff(f) >= 0) and f.size == 3
    assert np.min(np.abs(f / f_beam - 1)) < 5e-4


@pytest.mark.parametrize("call, message", [
    (lambda: ancf.luffing(profile="jerky"), "valid profiles are paper, smoothed"),
    (lambda: ancf.luffing(dt="fast"), "dt: must be a positive number of seconds"),
    (lambda: ancf.luffing(t_end=-1.0), "t_end: must be a positive number of seconds"),
    (lambda: ancf.static_deflection(angle_deg=float("nan")), "boom angle"),
    (lambda: ancf.static_deflection(nodes=1), "nodes"),
    (lambda: ancf.static_deflection(method="guess"), "unknown static method"),
    (lambda: ancf.static_deflection(method="split-iteration", second_order=True), "Newton only"),
    (lambda: ancf.natural_frequencies(count=0), "count"),
    (lambda: reference.beam_deflection(theory="plate"), "theory must be one of"),
    (lambda: reference.luffing(profile="jerky"), "valid profiles"),
    (lambda: reference.solve({"kind": "static", "level": "huge"}), "level"),
])
def test_bad_input_is_refused_in_one_line(call, message):
    with pytest.raises((ValueError, ProblemError), match=message) as err:
        call()
    assert "\n" not in str(err.value)


def test_the_api_loads_lazily():
    """`import ancf` and `import reference` load neither the solver's modules nor dolfinx until a function is used."""
    code = ("import sys, ancf, reference; import ancf.constraints; "
            "print(any(m in sys.modules for m in ('ancf.api', 'ancf.statics', 'reference.api', 'dolfinx', 'scipy')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.solid
def test_solid_luffing_starts_at_the_solids_static_deflection():
    """The modal reference with its static correction gives the static solid's w at rest for any number of modes
    (reference/modal_response.py), here 8 modes on the coarse level."""
    boom = PAPER.with_(tip_mass=50.0)
    t, w = reference.luffing(boom, "paper", t_end=2.0, samples=201, level="coarse", modes=8)
    assert t[0] == 0.0 and t[-1] == 2.0 and w.shape == (201,)
    assert w[0] == pytest.approx(reference.static_deflection(boom, 0.0, level="coarse"), rel=1e-6)
    assert np.ptp(w) > 1e-3
