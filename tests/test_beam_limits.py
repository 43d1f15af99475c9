"""ANCF cantilevers against closed-form beam theory, converging with the number of elements.

References: Euler-Bernoulli cantilever, tip load v = P L^3 / (3 E I), own weight v = q L^4 / (8 E I);
Timoshenko adds P L / (k G A) and q L^2 / (2 k G A). The ANCF element with mu = 0 has G = E / 2 and,
its shear strain being constant over the section, k = 1: it converges to that Timoshenko beam. For
this slender beam (L/h = 60) the shear part is 2e-4 of the bending part, so the converged value also
lies within 0.1 % of Euler-Bernoulli. The error of the linear r_y interpolation (shear locking under a
varying moment) falls as the square of the element length.
"""
import numpy as np

from problem.boom import Boom
from tests.test_element import _clamped_cantilever

BOOM = Boom(length=6.0, pin_distance=1.0)
EI = BOOM.youngs_modulus * BOOM.second_moment
GA = BOOM.youngs_modulus / 2 * BOOM.area
P = -1000.0
Q = BOOM.density * BOOM.area * BOOM.gravity


def test_tip_load_converges_to_timoshenko():
    eb = P * BOOM.length**3 / (3 * EI)
    timo = eb + P * BOOM.length / GA
    ns = (2, 4, 8, 16, 32, 64, 128)
    errors = [abs(_clamped_cantilever(BOOM, n, tip_force=(0, P, 0))[0] / timo - 1) for n in ns]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors       # monotone convergence
    assert errors[-1] < 3e-5
    order = np.log(errors[-2] / errors[-1]) / np.log(2)
    assert 1.8 < order < 2.2, order
    assert abs(_clamped_cantilever(BOOM, 32, tip_force=(0, P, 0))[0] / eb - 1) < 1e-3


def test_own_weight_converges_to_timoshenko():
    eb = -Q * BOOM.length**4 / (8 * EI)
    timo = eb - Q * BOOM.length**2 / (2 * GA)
    ns = (2, 4, 8, 16, 32, 64, 128)
    errors = [abs(_clamped_cantilever(BOOM, n, weight=True)[0] / timo - 1) for n in ns]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 3e-5
    order = np.log(errors[-2] / errors[-1]) / np.log(2)
    assert 1.8 < order < 2.2, order
    assert abs(_clamped_cantilever(BOOM, 32, weight=True)[0] / eb - 1) < 1e-3
