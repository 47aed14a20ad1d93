"""course.validate: one check per idea, and the simulations use them."""

from __future__ import annotations

import numpy as np
import pytest

from course import timing
from course.sims import filter_precision as fp
from course.sims import information_bench as ib
from course.sims import overconfidence as meter
from course.sims import propagation_bench as pb
from course.validate import (
    SYMMETRY_RTOL,
    in_range,
    one_of,
    positive_float,
    positive_int,
    symmetric,
)


@pytest.mark.parametrize("good", [1, 50, np.int64(7), np.int32(2)])
def test_positive_int_takes_integers(good):
    assert positive_int(good, "N") == int(good) and type(positive_int(good, "N")) is int


@pytest.mark.parametrize("bad", [True, False, np.bool_(True), 50.0, 2.5, "50", None, 0, -3])
def test_positive_int_refuses_bools_floats_and_small_values(bad):
    with pytest.raises(ValueError, match="N must be an integer"):
        positive_int(bad, "N")


def test_minimum_zero_allows_seeds():
    assert positive_int(0, "seed", minimum=0) == 0
    with pytest.raises(ValueError):
        positive_int(-1, "seed", minimum=0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), True, "1"])
def test_positive_float_refuses(bad):
    with pytest.raises(ValueError):
        positive_float(bad, "q")


def test_in_range_is_half_open_unless_told():
    assert in_range(0.0, "rho", 0.0, 1.0) == 0.0
    with pytest.raises(ValueError):
        in_range(1.0, "rho", 0.0, 1.0)
    assert in_range(1.0, "p", 0.0, 1.0, include_hi=True) == 1.0
    with pytest.raises(ValueError):
        one_of("lu", "form", ("naive", "joseph"))


def test_symmetry_has_one_stated_tolerance():
    """Asymmetry just inside SYMMETRY_RTOL passes; ten times it fails."""
    A = np.array([[4.0, 1.0], [1.0, 3.0]])
    inside = A.copy()
    inside[0, 1] += 0.5 * SYMMETRY_RTOL * 4.0
    symmetric(inside, "P")
    outside = A.copy()
    outside[0, 1] += 10 * SYMMETRY_RTOL * 4.0
    with pytest.raises(ValueError, match="not symmetric"):
        symmetric(outside, "P")
    with pytest.raises(ValueError, match="square"):
        symmetric(np.ones((2, 3)), "P")


@pytest.mark.parametrize("call", [
    lambda: meter.run(N=True),
    lambda: meter.run(N=50.0),
    lambda: meter.ensemble(draws=100.0),
    lambda: meter.run(seed=1.0),
    lambda: pb.run(n=900.0),
    lambda: pb.run(n=True),
    lambda: fp.run(steps=400.0),
    lambda: fp.run(dtype="float16"),
    lambda: ib.run(sigma_ultrasonic=True),
    lambda: timing.best_time(lambda: None, repeats=True),
    lambda: timing.best_time(lambda: None, number=2.0),
], ids=["meter-N-bool", "meter-N-float", "ensemble-draws-float", "meter-seed-float",
        "bench-n-float", "bench-n-bool", "precision-steps-float", "precision-dtype",
        "info-sigma-bool", "timing-repeats-bool", "timing-number-float"])
def test_the_models_use_the_checks(call):
    with pytest.raises(ValueError):
        call()
