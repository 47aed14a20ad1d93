"""irls_batch with a tune, a sweep cap and a step tolerance per fit, against irls fit for fit.

The oracle is the lab's one-fit ``irls`` called row by row with that row's
settings: every row of the batch must be that fit (theta and w to 1e-12, the
same scale, sweep count and verdict), whatever the other rows are doing.
"""

from __future__ import annotations

import numpy as np
import pytest

import irls_lab as il

XB, ZB = il.bench_points()
HB = il.line_design(XB)
COLD = il.two_point_line(XB, ZB, il.BENCH_OUTLIER, il.BENCH_OUTLIER + 1)


def _lines(seed, B, N=25):
    """B contaminated lines on one design (a fifth of the points thrown by 5 to 15)."""
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 10.0, N))
    Z = 1.0 + 2.0 * x + 0.3 * rng.standard_normal((B, N))
    bad = rng.random((B, N)) < 0.2
    Z[bad] += rng.choice([-1.0, 1.0], bad.sum()) * rng.uniform(5, 15, bad.sum())
    return il.line_design(x), Z


def _assert_rows_are_irls(out, H, Z, kernel, tunes, starts, scale, caps, tols):
    for b in range(Z.shape[0]):
        t0 = None if starts is None else starts[b]
        one = il.irls(H, Z[b], kernel, float(tunes[b]), theta0=t0, scale=scale,
                      iters=int(caps[b]), tol=float(tols[b]))
        assert out.theta[b] == pytest.approx(one.theta, abs=1e-12, rel=1e-12), b
        assert out.w[b] == pytest.approx(one.w, abs=1e-12, rel=1e-12), b
        assert out.scale[b] == pytest.approx(one.scale, rel=1e-12), b
        assert (out.sweeps[b], out.converged[b]) == (one.sweeps, one.converged), b


@pytest.mark.parametrize("kernel, scale", [("cauchy", 1.0), ("huber", 1.0), ("cauchy", "mad"),
                                           (il.HUBER, "mad")])
def test_per_fit_tune_cap_and_tol_are_irls_row_by_row(kernel, scale):
    """Each row has its own tune (some shared, so the weight function is called once for a
    group), its own cap (some fits stop there unconverged) and its own tolerance."""
    H, Z = _lines(3, 36)
    rng = np.random.default_rng(4)
    tunes = rng.choice([0.3, 0.7, 1.345, 2.3849], Z.shape[0])
    caps = rng.choice([3, 8, 500], Z.shape[0])
    tols = rng.choice([1e-6, 1e-12], Z.shape[0])
    starts = rng.normal([1.0, 2.0], 0.5, (Z.shape[0], 2))
    out = il.irls_batch(H, Z, kernel, tunes, theta0=starts, scale=scale, iters=caps, tol=tols)
    _assert_rows_are_irls(out, H, Z, kernel, tunes, starts, scale, caps, tols)
    assert not out.converged.all() and out.converged.any()
    assert np.unique(out.sweeps).size > 3


def test_a_sweep_over_c_on_one_data_set():
    """The bench's basin sweep: one data set repeated, warm and cold start at each width, to
    convergence, rows stopping many sweeps apart."""
    cs = np.repeat(np.linspace(0.2, 1.0, 17), 2)
    starts = np.tile([il.irls(HB, ZB, "huber", 1.0, scale=1.0).theta, COLD], (17, 1))
    Z = np.repeat(ZB[None, :], cs.size, axis=0)
    out = il.irls_batch(HB, Z, "cauchy", cs, theta0=starts, scale=1.0, iters=10_000, tol=1e-12)
    _assert_rows_are_irls(out, HB, Z, "cauchy", cs, starts, 1.0, np.full(cs.size, 10_000),
                          np.full(cs.size, 1e-12))
    assert out.converged.all() and out.sweeps.max() > 4 * out.sweeps.min()


def test_a_callable_weight_gets_one_float_tune_per_call():
    """A weight function written for irls (a float tune) works unchanged with per-fit tune."""
    seen = []

    def tukey_weight(r, t):
        seen.append(t)
        assert isinstance(t, float)
        return np.where(np.abs(r) < t, (1.0 - (r / t) ** 2) ** 2, 0.0)

    H, Z = _lines(5, 12)
    tunes = np.array([4.685, 6.0, 4.685] * 4)
    out = il.irls_batch(H, Z, tukey_weight, tunes, theta0=[1.0, 2.0], scale="mad", iters=30)
    assert set(seen) == {4.685, 6.0}
    _assert_rows_are_irls(out, H, Z, tukey_weight, tunes, np.tile([1.0, 2.0], (12, 1)), "mad",
                          np.full(12, 30), np.full(12, 1e-10))


def test_equal_per_fit_settings_are_the_scalar_call_bit_for_bit():
    H, Z = _lines(6, 20)
    one = il.irls_batch(H, Z, "huber", 1.0, scale=1.0, iters=40, tol=1e-9)
    many = il.irls_batch(H, Z, "huber", np.full(20, 1.0), scale=1.0, iters=np.full(20, 40),
                         tol=np.full(20, 1e-9))
    for field in ("theta", "w", "scale", "sweeps", "converged"):
        assert np.array_equal(getattr(one, field), getattr(many, field)), field


def test_a_capped_row_is_irls_stopped_at_that_sweep():
    """The docstring's example: c = 1 capped at two sweeps is the uncapped fit's second
    iterate, beside fits that run on."""
    H = [[1, 0], [1, 1], [1, 2], [1, 3]]
    out = il.irls_batch(H, [[1, 3, 5, 0]] * 3, "cauchy", [1.0, 0.5, 1.0], theta0=[1.0, 2.0],
                        scale=1.0, iters=[50, 50, 2])
    full = il.irls(H, [1, 3, 5, 0], "cauchy", 1.0, theta0=[1.0, 2.0], scale=1.0)
    assert out.theta[2] == pytest.approx(full.theta_trace[1], abs=1e-12)
    assert out.theta[0] == pytest.approx(full.theta, abs=1e-12)
    assert list(out.sweeps) == [full.sweeps, 7, 2]
    assert list(out.converged) == [True, True, False]


@pytest.mark.parametrize("kw, match", [
    ({"tune": [1.0, 2.0]}, "tune must be a scalar or have shape"),
    ({"tune": [1.0, 2.0, 0.0, 1.0]}, "tune must be positive"),
    ({"tune": [1.0, 2.0, np.nan, 1.0]}, "tune must be positive"),
    ({"iters": [5, 5, 5]}, "iters must be a scalar or have shape"),
    ({"iters": [5.0, 5.0, 5.0, 5.0]}, "iters must hold positive integers"),
    ({"iters": [5, 0, 5, 5]}, "iters must be a positive integer"),
    ({"iters": [True, True, True, True]}, "iters must hold positive integers"),
    ({"tol": [1e-8, -1.0, 1e-8, 1e-8]}, "tol must be positive"),
    ({"tol": [[1e-8] * 4]}, "tol must be a scalar or have shape"),
])
def test_per_fit_settings_are_checked(kw, match):
    H, Z = _lines(7, 4)
    args = {"tune": 1.0} | kw
    tune = args.pop("tune")
    with pytest.raises(ValueError, match=match):
        il.irls_batch(H, Z, "huber", tune, scale=1.0, **args)
