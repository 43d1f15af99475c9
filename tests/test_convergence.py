"""The one rule for a reference's own error (reference/convergence.py), numpy only."""
import math

import numpy as np
import pytest

from reference.convergence import GCI_SAFETY, estimate, finest_error_bound, level_estimate, richardson

H = np.array([1.0, 0.5, 1 / 3])


def test_richardson_recovers_a_known_limit():
    """f = 2 + 3 h^1.7 on h = 1, 1/2, 1/3: the limit 2 and the order 1.7; oscillation gives no order."""
    limit, order = richardson(H, 2 + 3 * H ** 1.7)
    assert abs(limit - 2) < 1e-10 and abs(order - 1.7) < 1e-8
    assert richardson(H, np.array([1.0, 2.0, 1.5]))[1] is None


def test_monotone_levels_are_extrapolated_and_their_error_is_the_finest_distance():
    f = 2 + 3 * H ** 1.7
    e = estimate(H, f)
    assert e.rule == "richardson" and e.converged and abs(e.order - 1.7) < 1e-8
    assert abs(e.value - 2) < 1e-10 and abs(e.error - abs(f[-1] - 2) / 2) < 1e-10


@pytest.mark.parametrize("f", [[1.0, 1.02, 1.01], [1.0, 0.99, 1.0 + 1e-9], [1.01, 1.0, 1.0]])
def test_non_monotone_levels_give_their_spread_never_zero(f):
    """Oscillating levels (or two that agree by chance) have no order: the finest is the value and its
    error is the spread of the three levels, not its distance to itself (which is 0)."""
    e = estimate(H, f)
    assert e.rule == "spread" and not e.converged and e.order is None
    assert e.value == f[-1]
    assert e.error == pytest.approx((max(f) - min(f)) / abs(f[-1]))
    assert e.error > 0


def test_two_levels_assume_order_two():
    """(f2 - f1) / ((h1 / h2)^2 - 1): the error of the finer level if the order is 2."""
    e = estimate([1.0, 0.5], [1.03, 1.01])
    assert e.rule == "assumed-order" and e.value == 1.01
    assert e.error == pytest.approx(0.02 / 3 / 1.01)


def test_one_level_has_no_estimate():
    e = estimate([1.0], [3.0])
    assert e.value == 3.0 and math.isnan(e.error) and e.rule == "none"


def test_a_coarser_level_as_reference_carries_its_distance_and_the_best_estimates_error():
    f = 2 + 3 * H ** 1.7
    e = level_estimate(H, f, 1)
    best = estimate(H, f)
    assert e.value == f[1] and e.error == pytest.approx(abs(f[1] - 2) / 2 + best.error)


def test_mismatched_levels_are_refused():
    with pytest.raises(ValueError, match="one value per level"):
        estimate([1.0, 0.5], [1.0])


def test_grid_convergence_index_factor():
    """With an observed order p, the finest level's bound is GCI_SAFETY / ((h2/h3)^p - 1) times the last change."""
    factor, order = finest_error_bound(H, 2 + 3 * H ** 2.0)
    assert abs(order - 2) < 1e-8 and factor == pytest.approx(GCI_SAFETY / (1.5 ** 2 - 1))
    assert finest_error_bound(H, [1.0, 2.0, 1.5]) == (1.0, None)
