"""Issue 29's recomputations, by an IRLS written here (not ``irls_lab.irls``).

Each test re-derives a number that decides one of the review's corrections of
Chapters 3 and 4 (masking and swamping, Huber's recovery on the bench, the
displacement beside the bounded share, the far-end leverage, the cluster's
spurious basin, the consensus fix) and checks the chapter's ledger against it.
Only the data come from ``irls_lab`` (the published points).
"""

from __future__ import annotations

import numpy as np
import pytest

import irls_lab as il


def _wls(H, y, w):
    """Weighted least squares by NumPy's SVD solver on sqrt(w)-scaled rows."""
    s = np.sqrt(w)
    return np.linalg.lstsq(H * s[:, None], y * s, rcond=None)[0]


def _irls(H, y, weight, theta, tol=1e-12, iters=100_000):
    """Plain IRLS: freeze the weights, solve, stop when no parameter moves by tol."""
    for _ in range(iters):
        new = _wls(H, y, weight(y - H @ theta))
        if np.max(np.abs(new - theta)) < tol:
            return new
        theta = new
    raise AssertionError("IRLS did not converge")


def huber(delta):
    return lambda r: np.minimum(1.0, delta / np.maximum(np.abs(r), 1e-300))


def cauchy(c):
    return lambda r: 1.0 / (1.0 + (r / c) ** 2)


def design(x):
    return np.column_stack([np.ones(len(x)), x])


@pytest.fixture(scope="module")
def ch3(ledgers):
    return {e["key"]: e for e in ledgers["ch3"]["entries"]}


@pytest.fixture(scope="module")
def ch4(ledgers):
    return {e["key"]: e for e in ledgers["ch4"]["entries"]}


FOUR_X, FOUR_Z = np.arange(4.0), np.array([1.0, 3.0, 5.0, 0.0])


@pytest.mark.book
def test_four_points_mask_the_outlier_and_swamp_x2(ch3):
    H = design(FOUR_X)
    r = FOUR_Z - H @ _wls(H, FOUR_Z, np.ones(4))
    order = np.argsort(-np.abs(r))
    assert order[0] == 2 and order[0] != 3                     # swamped: x = 2 is flagged
    assert abs(r[3]) < abs(r[2])                               # masked: the outlier is not
    assert ch3["ex1_masking_words"]["status"] == "erratum"
    assert "swamping" in ch3["ex1_masking_words"]["note"]


@pytest.mark.book
def test_consensus_alone_does_not_fix_huber_and_mad_there_is_zero(ch3):
    H = design(FOUR_X)
    th = _irls(H, FOUR_Z, huber(1.0), np.array([1.0, 2.0]))
    assert abs(th[1] - 2.0) > 1.0                              # walks back to a wrong line
    assert ch3["fm1_huber_cons_err"]["computed"] == pytest.approx(abs(th[1] - 2.0), abs=1e-6)
    r = FOUR_Z - H @ np.array([1.0, 2.0])
    assert np.allclose(r, [0, 0, 0, -7])
    assert np.median(np.abs(r - np.median(r))) == 0.0          # the MAD has nothing to measure
    th_c = _irls(H, FOUR_Z, cauchy(1.0), _wls(H, FOUR_Z, np.ones(4)))
    assert ch3["fm1_cauchy_ols_err"]["computed"] == pytest.approx(abs(th_c[1] - 2.0), abs=1e-6)
    good = _irls(H, FOUR_Z, cauchy(1.0), np.array([1.0, 2.0]))
    assert abs(good[1] - 2.0) < 0.2                            # kernel + start + scale: recovers


@pytest.fixture(scope="module")
def bench():
    x, y = il.bench_points()
    return x, y, design(x), il.BENCH_OUTLIER


@pytest.mark.book
def test_plain_huber_from_least_squares_recovers_on_the_bench(ch4, bench):
    x, y, H, k = bench
    o = _wls(H, y, np.ones(len(y)))
    th = _irls(H, y, huber(1.0), o)
    assert th == pytest.approx([1.0642, 1.9897], abs=5e-5)
    assert abs(th[0] - 1) < 0.1 * abs(o[0] - 1)
    assert ch4["big14_huber_recovers"]["computed"] == pytest.approx(abs(th[0] - 1), abs=1e-8)
    assert ch4["big14_ols_a"]["computed"] == pytest.approx(abs(o[0] - 1), abs=1e-12)
    # sweep 0 swamps five good points and flags the outlier hardest
    w0 = huber(1.0)(y - H @ o)
    assert int(np.sum(np.delete(w0, k) < 1)) == 5 and int(np.argmin(w0)) == k


@pytest.mark.book
def test_the_share_stays_half_while_the_l2_line_runs_away(ch4, bench):
    x, y, H, k = bench
    y = y.copy()
    y[k] = -1000.0
    o = _wls(H, y, np.ones(len(y)))
    r = y - H @ o
    assert abs(r[k]) / np.abs(r).sum() == pytest.approx(0.5, abs=1e-12)
    assert o == pytest.approx([-85.4, 4.87], abs=0.05)
    assert ch4["y1000_l2_a"]["computed"] == pytest.approx(o[0], abs=1e-9)
    assert ch4["y1000_l2_b"]["computed"] == pytest.approx(o[1], abs=1e-9)
    th = _irls(H, y, huber(1.0), o)
    assert ch4["y1000_h_a"]["computed"] == pytest.approx(th[0], abs=1e-8)
    assert ch4["y1000_h_b"]["computed"] == pytest.approx(th[1], abs=1e-8)


@pytest.mark.book
def test_huber_caps_the_far_end_point(ch4):
    x, y = il.bench_points(clean=True)
    y = y.copy()
    y[13] -= 15.0                                     # the far-end construction (pull 15.0)
    H = design(x)
    o = _wls(H, y, np.ones(14))
    th = _irls(H, y, huber(1.0), o)
    r13 = y[13] - H[13] @ th
    assert r13 == pytest.approx(-14.6, abs=0.05)
    assert ch4["far13_h_r"]["computed"] == pytest.approx(r13, abs=1e-6)
    assert ch4["far13_h_w"]["computed"] == pytest.approx(1 / abs(r13), abs=1e-8)
    ratio = abs(o[1] - 2) / abs(th[1] - 2)
    assert ratio > 5 and ch4["far_huber_cut"]["computed"] == pytest.approx(ratio, rel=1e-6)
    # hat value of x = 10 among the fourteen abscissae, from its closed form
    hat = 1 / 14 + (x[13] - x.mean()) ** 2 / ((x - x.mean()) ** 2).sum()
    assert ch4["far13_hat"]["computed"] == pytest.approx(hat, abs=1e-12)


@pytest.mark.book
def test_the_clusters_second_minimum_is_not_the_cluster(ch4):
    x, y = il.bench_points(clean=True)
    z = y.copy()
    z[[5, 6, 7]] -= il.BENCH_PULL
    H = design(x)
    b = (z[7] - z[5]) / (x[7] - x[5])
    cold = _irls(H, z, cauchy(1.0), np.array([z[5] - b * x[5], b]))
    r = z - H @ cold
    assert ch4["ns_cluster_b"]["computed"] == pytest.approx(cold[1], abs=1e-6)
    assert int(np.sum(np.abs(r[[5, 6, 7]]) > 1.0)) == 2
    own = _wls(H[[5, 6, 7]], z[[5, 6, 7]], np.ones(3))
    assert ch4["ns_cluster_ls_b"]["computed"] == pytest.approx(own[1], abs=1e-12)
    moved = _irls(H, z, cauchy(1.0), own)
    assert np.max(np.abs(moved - own)) > 1.0 and np.allclose(moved, cold, atol=1e-6)
