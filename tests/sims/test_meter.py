"""The Overconfidence Meter's model against independent computations."""

from __future__ import annotations

import numpy as np
import pytest

from course.numerics.random_walk import steady_state_posterior
from course.sims import overconfidence as meter


def expected_mean_nis(q_ratio, N, q=meter.Q_TRUE, r=meter.R_MEAS):
    """E[mean NIS] for white measurement noise, from the error-variance recursion.

    The filter's covariance does not depend on the data, so the true error
    variance can be carried alongside it: prior error e- = e+ + w, innovation
    y = e- + v, posterior error e+ = (1 - K) e- - K v.
    """
    Qf = q_ratio * q
    P = steady_state_posterior(Qf, r)
    V = P                                   # true posterior error variance at the start
    total = 0.0
    for _ in range(N):
        Pm, Vm = P + Qf, V + q
        S = Pm + r
        total += (Vm + r) / S
        K = Pm / S
        P = (1 - K) * Pm
        V = (1 - K) ** 2 * Vm + K * K * r
    return total / N


@pytest.mark.parametrize("q_ratio", [1.0, 0.06, 0.02])
def test_mean_nis_matches_the_variance_recursion(q_ratio):
    """With white noise, the simulated mean NIS agrees with the analytic expectation."""
    ens = meter.ensemble(q_ratio, 0.0, N=50, draws=4000, seed=99)
    expected = expected_mean_nis(q_ratio, 50)
    assert abs(ens["mean_nis"] - expected) < 4 * ens["mean_nis_se"], (ens["mean_nis"], expected)
    if q_ratio == 1.0:
        assert expected == pytest.approx(1.0, abs=1e-12)        # honest from the first step


def test_measurement_noise_is_ar1_with_variance_r():
    rng = np.random.default_rng(5)
    sim = meter._simulate(1.0, 0.8, 400, 400, rng)
    v = sim.z - sim.x
    assert v.var() == pytest.approx(meter.R_MEAS, rel=0.03)
    lag1 = np.mean(v[:, 1:] * v[:, :-1]) / np.mean(v * v)
    assert lag1 == pytest.approx(0.8, abs=0.01)


def test_run_returns_plain_data():
    d = meter.run(0.06, 0.3, 20, seed=1).as_dict()
    for key in ("truth", "estimate", "sigma", "innovation", "S", "nis"):
        assert isinstance(d[key], list) and len(d[key]) == 20
        assert all(isinstance(v, float) for v in d[key])
    assert isinstance(d["mean_nis"], float) and isinstance(d["verdict"], str)


@pytest.mark.parametrize("bad", [dict(rho=1.0), dict(rho=-0.1), dict(q_ratio=0.0)])
def test_bad_knobs_are_refused(bad):
    kw = dict(q_ratio=1.0, rho=0.0) | bad
    with pytest.raises(ValueError):
        meter.run(**kw)
