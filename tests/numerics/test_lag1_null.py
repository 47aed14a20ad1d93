"""The exact null law of the lag-1 autocorrelation against independent computations."""

import math

import numpy as np
import pytest

from course.numerics.lag1_null import lag1_critical, lag1_tail, lag1_two_sided_p


@pytest.mark.parametrize("c", [0.05, 0.2, 0.35, 0.45])
def test_two_samples_match_the_closed_form(c):
    # N = 2: rho1 = y0 y1 / (y0^2 + y1^2) = sin(2 phi) / 2 with phi uniform on the circle,
    # so P(|rho1| >= c) = 1 - (2 / pi) arcsin(2 c).
    assert lag1_two_sided_p(c, 2) == pytest.approx(1 - 2 / math.pi * math.asin(2 * c), abs=1e-9)


def test_eight_samples_match_a_seeded_simulation():
    draws = 200_000
    y = np.random.default_rng(123).standard_normal((draws, 8))
    r = (y[:, 1:] * y[:, :-1]).sum(1) / (y ** 2).sum(1)
    for c in (0.3, 0.5, 0.6405):
        p = np.mean(r >= c)
        se = math.sqrt(p * (1 - p) / draws)
        assert abs(lag1_tail(c, 8) - p) < 4 * se


def test_the_law_is_symmetric_and_the_median_is_zero():
    assert lag1_tail(0.0, 8) == pytest.approx(0.5, abs=1e-9)
    assert lag1_tail(-0.3, 8) == pytest.approx(1 - lag1_tail(0.3, 8), abs=1e-9)


def test_critical_value_has_its_size_and_tends_to_bartlett():
    c8 = lag1_critical(8)
    assert lag1_two_sided_p(c8, 8) == pytest.approx(0.05, abs=1e-9)
    assert c8 < 1.96 / math.sqrt(8)                  # Bartlett is conservative at N = 8
    # for large N the exact point approaches 1.96 / sqrt(N) (relative gap O(1/N))
    assert lag1_critical(400) == pytest.approx(1.96 / math.sqrt(400), rel=0.02)


def test_inputs_are_checked():
    with pytest.raises(ValueError):
        lag1_tail(0.2, 1)
    with pytest.raises(ValueError):
        lag1_tail(1.5, 8)
