"""The Exudyn comparison (verify/exudyn_models.py, `benchmark --exudyn`): the clear error without exudyn,
and, where exudyn is installed, its models of our boom against ours on small cases (a few seconds)."""
import importlib.util
import math
import sys

import numpy as np
import pytest

from ancf import dynamics, statics
from ancf.assembly import assemble
from problem import luffing
from problem.boom import PAPER
from verify import exudyn_models
from verify.__main__ import main as boomcheck


@pytest.fixture
def no_exudyn(monkeypatch):
    monkeypatch.setitem(sys.modules, "exudyn", None)        # import exudyn raises ImportError


def test_benchmark_without_exudyn_says_how_to_install(no_exudyn, capsys):
    assert boomcheck(["benchmark", "--exudyn", "--repeat", "1"]) == 2
    err = capsys.readouterr().err
    assert "pip install exudyn==1.13.6" in err and "make benchmark-exudyn" in err and len(err.splitlines()) == 1


def test_models_without_exudyn_exit_2(no_exudyn, capsys):
    assert exudyn_models.main(["statics"]) == 2
    assert "pip install exudyn==1.13.6" in capsys.readouterr().err


needs_exudyn = pytest.mark.skipif(importlib.util.find_spec("exudyn") is None,
                                  reason="exudyn is not installed (pip install exudyn==1.13.6)")


@needs_exudyn
@pytest.mark.parametrize("element", exudyn_models.ELEMENTS)
def test_static_w_agrees_with_ours(element):
    """N = 28, 30 deg, 50 kg: within 1 % of our second-order Newton (Exudyn's beams are geometrically
    nonlinear: against our linear w they differ by the axial force's 1 %; the elements differ too)."""
    boom = PAPER.with_(tip_mass=50.0)
    ours = statics.second_order_newton(assemble(boom, 28), math.radians(30.0)).tip_deflection
    assert exudyn_models.static_w(boom, 28, 30.0, element) == pytest.approx(ours, rel=0.01)


@needs_exudyn
def test_first_50_ms_of_luffing_agree_with_ours():
    """The impulse at t = 0 and 50 steps of Newmark: w(t) within 0.2 % of the swing it starts."""
    t, phi, w = exudyn_models.simulate(PAPER, 28, luffing.PAPER, 1e-3, 0.05)
    ours = dynamics.simulate(assemble(PAPER, 28), luffing.PAPER, dt=1e-3, t_end=0.05)
    assert t.size == ours.t.size and np.allclose(t, ours.t)
    assert np.allclose(phi, ours.phi)
    drop = ours.tip_deflection[0] - ours.tip_deflection[-1]          # the tip lags the luffing boom
    assert np.max(np.abs(w - ours.tip_deflection)) < 0.02 * drop
    assert (w[0] - w[-1]) == pytest.approx(drop, rel=0.01)
