"""Invariants of the two Chapter 1/2 benches (plain data in, plain data out)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from course.sims import information_bench as ib
from course.sims import propagation_bench as pb


def test_propagation_bench_is_plain_data_and_deterministic():
    a = pb.run(sigma_bearing_deg=10.0, seed=3)
    b = pb.run(sigma_bearing_deg=10.0, seed=3)
    assert json.dumps(a) == json.dumps(b)
    assert len(a["cloud"]) == 900 and len(a["cloud"][0]) == 2
    assert pb.run(sigma_bearing_deg=10.0, seed=4)["cloud"] != a["cloud"]


def test_linearised_mean_and_ellipse_do_not_depend_on_the_seed():
    a, b = pb.run(seed=1), pb.run(seed=2)
    assert a["mean_linear"] == b["mean_linear"] and a["cov_linear"] == b["cov_linear"]


def test_exact_shift_grows_with_bearing_noise_and_is_range_times_shrinkage():
    res = pb.sweep([1.0, 2.0, 5.0, 10.0, 25.0, 40.0])
    shifts = [r["shift_exact"] for r in res]
    assert all(x < y for x, y in zip(shifts, shifts[1:], strict=False))
    for r in res:
        sb = math.radians(r["sigma_bearing_deg"])
        assert math.isclose(r["shift_exact"], r["r_range"] * (1 - math.exp(-sb * sb / 2)),
                            rel_tol=1e-12)


def test_shift_over_cross_range_sigma_does_not_depend_on_range():
    """(r (1 - e^{-s^2/2})) / (r s) depends on s only: coarse bearing, not long range, breaks it."""
    vals = [pb.run(r_range=r, sigma_bearing_deg=5.0, n=2)["shift_over_cross"]
            for r in (2.0, 10.0, 60.0)]
    assert max(vals) - min(vals) < 1e-12


def test_small_noise_cloud_fills_the_95_percent_ellipse():
    r = pb.run(sigma_bearing_deg=0.5, n=20_000, seed=1)
    se = math.sqrt(0.95 * 0.05 / 20_000)
    assert abs(r["inside_95"] - 0.95) < 4 * se


def test_large_noise_cloud_escapes_the_ellipse():
    assert pb.run(sigma_bearing_deg=25.0, n=20_000, seed=1)["inside_95"] < 0.6


def test_trace_ratio_exact_is_below_one_and_tends_to_one():
    res = pb.sweep([0.1, 10.0, 25.0], n=2)
    assert abs(res[0]["trace_ratio_exact"] - 1) < 1e-4
    assert res[1]["trace_ratio_exact"] < 1
    assert res[2]["trace_ratio_exact"] < res[1]["trace_ratio_exact"]


@pytest.mark.parametrize("bad", [dict(r_range=0.0), dict(sigma_range=-1.0),
                                 dict(sigma_bearing_deg=0.0), dict(n=1)])
def test_propagation_bench_refuses_bad_inputs(bad):
    with pytest.raises(ValueError):
        pb.run(**bad)


# ------------------------------------------------------------ information bench
@pytest.mark.parametrize("est", ib.ESTIMATORS)
def test_shares_sum_to_one_and_output_is_json(est):
    r = ib.run(estimator=est)
    assert math.isclose(sum(r["shares"]), 1.0, rel_tol=1e-12)
    json.dumps(r)


def test_ols_cannot_hear_the_sigma():
    vals = {ib.run(s, estimator="OLS")["estimate"] for s in (0.05, 0.1, 0.5, 1.0, 3.0)}
    assert max(vals) - min(vals) < 1e-12
    assert math.isclose(vals.pop(), sum(ib.READINGS) / 3, rel_tol=1e-12)


def test_wls_is_the_information_weighted_mean():
    for s in (0.1, 0.3, 1.0):
        w = np.array([1 / 0.01, 1 / 0.01, 1 / s ** 2])
        r = ib.run(s, estimator="WLS")
        assert math.isclose(r["estimate"], float(w @ np.array(ib.READINGS) / w.sum()),
                            rel_tol=1e-12)
        assert math.isclose(r["sigma"], 1 / math.sqrt(w.sum()), rel_tol=1e-12)
    # equal sigmas: WLS is OLS
    assert math.isclose(ib.run(0.1, estimator="WLS")["estimate"], sum(ib.READINGS) / 3,
                        rel_tol=1e-12)


def test_map_sigma_below_every_source_and_prior_share():
    r = ib.run(estimator="MAP", prior_sigma=0.05)
    assert r["sigma"] < min(0.1, 0.05)
    assert math.isclose(r["information"][3], 400.0, rel_tol=1e-12)
    # a very tight prior pins the estimate to the prior mean
    assert abs(ib.run(estimator="MAP", prior_sigma=1e-4)["estimate"] - 9.5) < 1e-5


def test_information_bench_refuses_bad_inputs():
    with pytest.raises(ValueError):
        ib.run(estimator="ML")
    with pytest.raises(ValueError):
        ib.run(sigma_ultrasonic=0.0)


# ------------------------------------------------------------ filter precision
def test_joseph_keeps_a_float32_covariance_positive_where_naive_breaks():
    from course.sims import filter_precision as fp

    naive = fp.run("naive", "float32")
    joseph = fp.run("joseph", "float32")
    assert naive["n_bad"] > 0 or naive["crashed_at"] is not None
    assert joseph["n_bad"] == 0 and joseph["crashed_at"] is None and joseph["cholesky_fails"] == 0
    assert min(joseph["min_eig"]) > 0 and joseph["max_asym"] == 0.0


def test_in_float64_both_forms_reach_the_same_steady_state():
    from course.sims import filter_precision as fp

    a, b = fp.run("naive", "float64"), fp.run("joseph", "float64")
    assert np.allclose(a["final_P"], b["final_P"], rtol=1e-6)
    # and the float32 Joseph run tracks the float64 answer to float32 accuracy
    c = fp.run("joseph", "float32")
    assert np.allclose(c["final_P"], b["final_P"], rtol=1e-3)
