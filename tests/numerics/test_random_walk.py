"""The scalar random-walk filter against the general Kalman update and the Riccati recursion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from course.numerics.random_walk import random_walk_filter, steady_state_posterior
from wls_lab import kalman_update


def riccati_posterior(q, r, steps=20_000):
    """Posterior variance by iterating the scalar Riccati recursion from P = 1."""
    P = 1.0
    for _ in range(steps):
        Pm = P + q
        P = Pm * r / (Pm + r)
    return P


@pytest.mark.parametrize("q", [0.001, 0.1 * 0.06, 0.1, 10.0])
def test_steady_state_is_the_riccati_fixed_point(q):
    assert math.isclose(steady_state_posterior(q, 1.0), riccati_posterior(q, 1.0), rel_tol=1e-9)


def test_each_step_is_the_general_kalman_update():
    """Step for step equal to wls_lab.kalman_update (Joseph form, Cholesky gain) on 1x1 data."""
    rng = np.random.default_rng(4)
    z = np.cumsum(rng.standard_normal(40)) + 0.5 * rng.standard_normal(40)
    q, r, P0, x0 = 0.3, 0.25, 2.0, 1.5
    run = random_walk_filter(z, q, r, P0, x0=x0)
    x, P = np.array([x0]), np.array([[P0]])
    for k, zk in enumerate(z):
        P_prior = P + q                                 # predict: F = 1, Q = q
        assert math.isclose(run.S[k], P_prior[0, 0] + r, rel_tol=1e-14)
        assert math.isclose(run.y[k], zk - x[0], rel_tol=1e-12, abs_tol=1e-12)
        x, P = kalman_update(x, P_prior, [zk], [[1.0]], [[r]])
        assert math.isclose(run.x_hat[k], x[0], rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(run.P[k], P[0, 0], rel_tol=1e-12)
        assert math.isclose(run.gain[k], P_prior[0, 0] / (P_prior[0, 0] + r), rel_tol=1e-14)


def test_a_batch_of_runs_is_each_run_alone():
    rng = np.random.default_rng(5)
    Z = rng.standard_normal((6, 25))
    x0 = rng.standard_normal(6)
    batch = random_walk_filter(Z, 0.1, 1.0, 0.4, x0=x0)
    for i in range(6):
        one = random_walk_filter(Z[i], 0.1, 1.0, 0.4, x0=x0[i])
        assert np.array_equal(batch.x_hat[i], one.x_hat)
        assert np.array_equal(batch.y[i], one.y)
        assert np.array_equal(batch.P, one.P)


def test_started_in_steady_state_the_covariance_stays_there():
    P = steady_state_posterior(0.1, 1.0)
    run = random_walk_filter(np.zeros(200), 0.1, 1.0, P)
    assert np.allclose(run.P, P, rtol=1e-12)


@pytest.mark.parametrize("bad", [dict(q=0.0), dict(r=-1.0), dict(P0=0.0), dict(q=True)])
def test_bad_inputs_are_refused(bad):
    kw = dict(q=0.1, r=1.0, P0=1.0) | bad
    with pytest.raises(ValueError):
        random_walk_filter(np.zeros(3), **kw)
    with pytest.raises(ValueError):
        random_walk_filter(np.zeros((2, 3, 4)), q=0.1, r=1.0, P0=1.0)
