"""Huber on a block's norm: its efficiency against the scalar closed form and a simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from course.numerics.block_kernels import block_huber_delta, block_huber_efficiency


@pytest.mark.parametrize("delta", [0.5, 1.0, 1.345, 2.0])
def test_one_dimension_is_hubers_closed_form(delta):
    # Huber (1964): (2 Phi(k) - 1)^2 / (2 Phi(k) - 1 - 2 k phi(k) + 2 k^2 (1 - Phi(k)))
    p = 2 * norm.cdf(delta) - 1
    closed = p * p / (p - 2 * delta * norm.pdf(delta) + 2 * delta ** 2 * norm.sf(delta))
    assert block_huber_efficiency(delta, 1) == pytest.approx(closed, rel=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_the_expectations_match_sampled_blocks(d):
    """The efficiency formula's three expectations, sampled from whitened Gaussian blocks.

    The sandwich form is (E[w] + E[r w'] / d)^2 / (E[r^2 w^2] / d); the samples estimate
    each mean directly from w = min(1, delta / r), so the integrals are checked independently.
    """
    delta, n = 1.345, 2_000_000
    r = np.linalg.norm(np.random.default_rng(29 + d).standard_normal((n, d)), axis=1)
    out = r > delta
    w = np.where(out, delta / r, 1.0)
    rwp = np.where(out, -delta / r, 0.0)                         # r w'(r)
    slope, power = w.mean() + rwp.mean() / d, (r * r * w * w).mean() / d
    sampled = slope * slope / power
    assert block_huber_efficiency(delta, d) == pytest.approx(sampled, abs=2e-3)


def test_simulated_location_estimates_show_the_loss():
    """IRLS location fits of 2-D blocks: the block-norm Huber variance over the mean's."""
    rng = np.random.default_rng(2029)
    B, n, delta = 3000, 60, 1.345
    e = rng.standard_normal((B, n, 2))
    mu = e.mean(axis=1)
    for _ in range(200):                                     # fixed point of the weighted mean
        r = np.linalg.norm(e - mu[:, None, :], axis=2)
        w = np.minimum(1.0, delta / np.maximum(r, 1e-300))
        mu = (w[..., None] * e).sum(axis=1) / w.sum(axis=1)[:, None]
    eff = e.mean(axis=1).var(axis=0, ddof=1).sum() / mu.var(axis=0, ddof=1).sum()
    # 3000 replications: the ratio's standard error is about 0.4 %; 1.5 % is over three of them
    assert eff == pytest.approx(block_huber_efficiency(delta, 2), abs=0.015)
    assert eff < 0.95


def test_the_95_percent_thresholds():
    assert block_huber_delta(1) == pytest.approx(1.345, abs=5e-4)
    assert block_huber_delta(2) == pytest.approx(1.50, abs=5e-3)
    assert block_huber_delta(3) == pytest.approx(1.63, abs=5e-3)
    for d in (2, 3):
        assert block_huber_efficiency(block_huber_delta(d), d) == pytest.approx(0.95, abs=1e-9)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_refuses_a_bad_dimension(bad):
    with pytest.raises(ValueError):
        block_huber_efficiency(1.0, bad)
