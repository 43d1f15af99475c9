"""The closed-form sensitivity of the post-braking amplitude to the first-mode frequency."""
import math

import pytest

from problem.boom import Boom
from verify.post_braking import (amplitude_factor, fitted_amplitude, measured_sensitivity,
                                 phase_sensitivity, ramp_filter, stiffness_sensitivity)


@pytest.mark.parametrize("f, t_r, rho", [(2.0315, 0.0, 0.0), (1.715, 0.0, 0.0), (2.0315, 0.5, 0.0),
                                         (1.715, 0.5, 0.0), (2.0315, 0.0, 0.01)])
def test_sensitivity_is_the_log_derivative_of_the_amplitude_factor(f, t_r, rho):
    h = 1e-6
    numeric = (math.log(amplitude_factor(f * (1 + h), t_r=t_r, rho=rho))
               - math.log(amplitude_factor(f * (1 - h), t_r=t_r, rho=rho))) / (math.log1p(h) - math.log1p(-h))
    assert phase_sensitivity(f, t_r=t_r, rho=rho) == pytest.approx(numeric, rel=1e-5)


def test_closed_forms_at_known_points():
    assert amplitude_factor(2.0) == pytest.approx(0.0, abs=1e-12)        # f T whole: full cancellation
    assert amplitude_factor(2.1) == pytest.approx(2.0, rel=1e-12)        # f T = 10.5: the vibrations add
    assert phase_sensitivity(2.1) == pytest.approx(0.0, abs=1e-9)        # cot(10.5 pi) = 0
    assert ramp_filter(2.0, 0.0) == 1.0
    assert ramp_filter(1.0, 0.5) == pytest.approx(math.pi / 4, rel=1e-6)  # the removable point 2 f t_r = 1
    assert ramp_filter(1.0 + 1e-7, 0.5) == pytest.approx(math.pi / 4, rel=1e-5)
    assert stiffness_sensitivity(2.0315) == pytest.approx(phase_sensitivity(2.0315) - 1.0)


def test_fitted_amplitude_of_a_sine_on_an_offset():
    import numpy as np
    t = np.arange(0.0, 10.0, 1e-3)
    w = -0.2 + 0.03 * np.cos(2 * np.pi * 2.03 * t + 0.4) + 0.002 * np.sin(2 * np.pi * 13.0 * t)
    assert fitted_amplitude(t, w, 2.03, 5.5) == pytest.approx(0.03, rel=2e-3)


@pytest.mark.parametrize("profile", ["paper", "smoothed"])
def test_closed_form_predicts_the_ancf_model(profile):
    # N = 28, no tip mass: f T = 10.19, near-cancellation, d ln A / d ln f about 48 (paper) by the
    # closed form; the ANCF runs with E scaled by (1 +- 0.002)^2 must show it within 5 %
    r = measured_sensitivity(Boom(), 28, profile, eps=2e-3, t_end=8.0)
    assert r["stiffness_closed_form"] > 30.0
    assert r["measured"] == pytest.approx(r["stiffness_closed_form"], rel=0.05)
