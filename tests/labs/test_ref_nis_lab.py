"""The nis_lab reference against independent computations and the lesson's printed numbers.

Oracles: numpy.linalg.solve (LU, not the Cholesky route under test),
scipy.linalg.cholesky, scipy.stats.chi2 quantiles, hand derivations and
naive O(K N) loops.  Lesson numbers cite Chapter 0 (and Chapter 5's drills).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import cholesky
from scipy.signal import lfilter
from scipy.stats import chi2

import nis_lab as nl

P_2X2 = np.array([[0.0100, 0.0040], [0.0040, 0.0025]])
E_2X2 = np.array([-0.12, 0.15])


def random_spd(rng, m, K=None):
    shape = (m, m) if K is None else (K, m, m)
    A = rng.normal(size=shape)
    return A @ np.swapaxes(A, -1, -2) + m * np.eye(m)


def test_two_cm_claim(lesson):
    """Chapter 0: sigma = 0.02 m reported, 0.40 m observed: NIS = 0.16 / 0.0004 = 400, sqrt = 20."""
    for S in (0.0004, [0.0004], [[0.0004]]):
        value = nl.nis(0.40, S)
        lesson.agrees(value, "400", "NIS of the 2 cm claim")
        lesson.agrees(np.sqrt(value), "20.0", "overconfidence factor in sigma")


@pytest.mark.book
def test_two_cm_claim_matches_the_chapter_ledger(printed):
    """The same 400, read from Chapter 0's ledger when the built book records it."""
    ch0 = printed.get("ch0", {})
    if "nis_2cm" not in ch0:
        pytest.skip("Chapter 0's ledger does not record nis_2cm (yet)")
    assert nl.nis(0.40, 0.0004) == pytest.approx(ch0["nis_2cm"], abs=0.5)


def test_the_2x2_example_by_hand(lesson):
    """Chapter 0: L = [[0.10, 0], [0.040, 0.030]] by hand, u = (-1.20, 6.60), u.u = 45.0; the
    adjugate route gives the same 45 (P^-1 e = (-100, 220))."""
    u = nl.whiten(E_2X2, P_2X2)
    for v, p in zip(u, ("\u22121.20", "6.60"), strict=True):
        lesson.agrees(v, p, "whitened error")
    L = cholesky(P_2X2, lower=True)
    assert L == pytest.approx(np.array([[0.10, 0.0], [0.040, 0.030]]), abs=1e-15)
    assert L @ u == pytest.approx(E_2X2, abs=1e-15)
    adj = np.array([[0.0025, -0.0040], [-0.0040, 0.0100]]) / 0.000009   # adjugate over determinant
    lesson.agrees(E_2X2 @ (adj @ E_2X2), "45.0", "NEES, adjugate route")
    lesson.agrees(nl.nis(E_2X2, P_2X2), "45.0", "NIS by whitening")
    lesson.agrees(nl.nees(E_2X2, P_2X2), "45.0", "NEES")


def test_nis_against_lu_solve_for_stacks():
    """Random stacks: nis(Y, S) equals y^T solve(S, y) row by row, for shared and per-update S."""
    rng = np.random.default_rng(1)
    for m in (1, 2, 3, 6):
        Y = rng.normal(size=(40, m))
        S = random_spd(rng, m)
        Sk = random_spd(rng, m, K=40)
        assert nl.nis(Y, S) == pytest.approx([y @ np.linalg.solve(S, y) for y in Y], rel=1e-10)
        per_update = [y @ np.linalg.solve(s, y) for y, s in zip(Y, Sk, strict=True)]
        assert nl.nis(Y, Sk) == pytest.approx(per_update, rel=1e-10)
        U = nl.whiten(Y, Sk)
        assert U.shape == (40, m) and np.einsum("km,km->k", U, U) == pytest.approx(nl.nis(Y, Sk))


def test_whitening_makes_the_covariance_the_identity():
    """The sample covariance of whitened N(0, S) draws is I to within Monte-Carlo error (3 SE)."""
    rng = np.random.default_rng(2)
    S = np.array([[4.0, 1.9], [1.9, 1.0]])
    n = 20_000
    Y = rng.multivariate_normal([0.0, 0.0], S, size=n)
    C = np.cov(nl.whiten(Y, S).T)
    assert np.abs(C - np.eye(2)).max() < 3 * np.sqrt(2 / n)       # SE of a variance ~ sqrt(2/n)


@pytest.mark.parametrize("S", [[[1.0, 2.0], [2.0, 1.0]], [[1.0, 0.0], [0.0, -1e-9]],
                               [[1.0, 0.5], [0.4, 1.0]], [[np.nan, 0.0], [0.0, 1.0]]])
def test_a_covariance_that_is_not_spd_raises(S):
    """Indefinite, negative, asymmetric or non-finite S: LinAlgError (the raise is the feature)."""
    with pytest.raises(np.linalg.LinAlgError):
        nl.nis([1.0, 1.0], S)


@pytest.mark.parametrize("y, S, shape", [([1.0, 2.0], np.eye(3), "(3, 3)"),
                                         ([1.0, 2.0], 4.0, "m = 2"),
                                         (np.ones((5, 2)), np.ones((4, 2, 2)), "(4, 2, 2)")])
def test_mismatched_shapes_name_the_shapes(y, S, shape):
    """Shape disagreements are ValueErrors whose message names the offending shape."""
    with pytest.raises(ValueError, match=shape.replace("(", r"\(").replace(")", r"\)")):
        nl.nis(y, S)


BAND_ROWS = {   # Chapter 0's table: (N, m) -> printed band on the window mean
    (30, 1): ("0.560", "1.566"), (50, 1): ("0.647", "1.428"), (50, 2): ("1.484", "2.591"),
    (100, 2): ("1.627", "2.411"), (500, 1): ("0.880", "1.128"), (50, 6): ("5.078", "6.998"),
}


@pytest.mark.parametrize("N, m", sorted(BAND_ROWS))
def test_band_rows(lesson, N, m):
    """Chapter 0's band table against scipy.stats.chi2 quantiles of N m degrees of freedom over N.

    Erratum: the (N = 50, m = 6) upper edge is chi2_0.975(300) / 50 = 6.997489, which rounds to
    6.997; the lesson prints 6.998.  Every other edge agrees.
    """
    lo, hi = nl.nis_band(N, m)
    exact = (chi2.ppf(0.025, N * m) / N, chi2.ppf(0.975, N * m) / N)
    assert (lo, hi) == pytest.approx(exact, rel=1e-12)
    p_lo, p_hi = BAND_ROWS[(N, m)]
    lesson.agrees(lo, p_lo, f"band ({N}, {m}) low edge")
    if (N, m) == (50, 6):
        lesson.erratum(hi, p_hi, "band (50, 6) high edge")
        lesson.agrees(hi, "6.997", "band (50, 6) high edge, correct")
    else:
        lesson.agrees(hi, p_hi, f"band ({N}, {m}) high edge")


def test_band_printouts_and_wilson_hilferty(lesson):
    """Chapter 0's code printouts: (0.6471, 1.4284), WH (0.6470, 1.4285), (1.4844, 2.5912),
    (0.8799, 1.1277); the WH hand sums 32.35 and 71.42 for d = 50."""
    for (N, m), printed in {(50, 1): ("0.6471", "1.4284"), (50, 2): ("1.4844", "2.5912"),
                            (500, 1): ("0.8799", "1.1277")}.items():
        for v, p in zip(nl.nis_band(N, m), printed, strict=True):
            lesson.agrees(v, p, f"nis_band({N}, {m})")
    lo, hi = nl.nis_band_wh(50, 1)
    lesson.agrees(lo, "0.6470", "WH low")
    lesson.agrees(hi, "1.4285", "WH high")
    lesson.agrees(50 * lo, "32.35", "WH low quantile")
    lesson.agrees(50 * hi, "71.42", "WH high quantile")
    for N, m in ((50, 1), (100, 2), (50, 6)):       # WH: three significant figures at d >= 50
        assert nl.nis_band_wh(N, m) == pytest.approx(nl.nis_band(N, m), rel=1e-3)


def test_band_input_errors():
    """Non-integer window (50.5, and also 50.0 and True, which are not ints), zero dimension or
    alpha outside (0, 1): ValueError."""
    for args in ((0, 1), (50.5, 1), (50.0, 1), (True, 1), (50, 0), (50, 1.0)):
        with pytest.raises(ValueError):
            nl.nis_band(*args)
    with pytest.raises(ValueError):
        nl.nis_band(50, 1, alpha=1.5)


def test_rolling_nis_against_a_naive_window_loop(lesson):
    """Prefix-sum window means equal a direct O(K N) mean; the 20x filter gives (50, 400.0,
    False)."""
    rng = np.random.default_rng(4)
    Y = rng.normal(size=(300, 2))
    Sk = random_spd(rng, 2, K=300)
    out = nl.rolling_nis(Y, Sk, N=50)
    assert type(out) is nl.RollingNIS
    values = np.array([y @ np.linalg.solve(s, y) for y, s in zip(Y, Sk, strict=True)])
    naive = np.array([values[j - 50:j].mean() for j in range(50, 301)])
    assert out.k.tolist() == list(range(50, 301)) and out.mean == pytest.approx(naive, rel=1e-12)
    assert out.k.dtype == np.int64 and out.inside.dtype == bool
    lo, hi = chi2.ppf(0.025, 100) / 50, chi2.ppf(0.975, 100) / 50
    assert out.inside.tolist() == ((naive >= lo) & (naive <= hi)).tolist()
    bad = np.full((50, 1), 0.4)
    out = nl.rolling_nis(bad, np.full((50, 1, 1), 4e-4), N=50)
    assert int(out.k[0]) == 50 and not out.inside[0]
    lesson.agrees(out.mean[0], "400.0", "window mean of the 20x filter")
    with pytest.raises(ValueError):
        nl.rolling_nis(np.ones((10, 1)), [[1.0]], N=50)
    for N in (50.0, True):
        with pytest.raises(ValueError, match="positive integer"):
            nl.rolling_nis(Y, Sk, N=N)


@pytest.mark.parametrize("m, K", [(2, 5000), (3, 700), (1, 400)])
def test_rolling_nis_on_a_stack_equals_the_per_update_solve(m, K):
    """One covariance per update (the closed-form 2x2 Cholesky for m = 2, LAPACK otherwise): every
    window mean equals the per-update numpy.linalg.solve loop to 1e-12, including covariances of
    very different scales and a condition number of 1e6."""
    rng = np.random.default_rng(20 + m)
    Sk = random_spd(rng, m, K=K) * rng.uniform(1e-4, 1e4, (K, 1, 1))
    if m == 2:
        Sk[::7] = np.diag([1.0, 1e-6])
    Y = np.einsum("kij,kj->ki", np.linalg.cholesky(Sk), rng.normal(size=(K, m)))
    values = np.array([y @ np.linalg.solve(s, y) for y, s in zip(Y, Sk, strict=True)])
    assert nl.nis(Y, Sk) == pytest.approx(values, rel=1e-12)
    naive = np.array([values[j - 40:j].mean() for j in range(40, K + 1)])
    assert nl.rolling_nis(Y, Sk, N=40).mean == pytest.approx(naive, rel=1e-12)


def test_closed_form_2x2_factor_is_lapacks():
    """The stack path's 2x2 factors equal numpy.linalg.cholesky's, and a stack holding one
    indefinite matrix raises LinAlgError as LAPACK does."""
    rng = np.random.default_rng(31)
    Sk = random_spd(rng, 2, K=200)
    assert nl._cholesky(Sk) == pytest.approx(np.linalg.cholesky(Sk), rel=1e-14, abs=1e-15)
    Sk[17] = [[1.0, 2.0], [2.0, 1.0]]
    with pytest.raises(np.linalg.LinAlgError):
        nl.nis(rng.normal(size=(200, 2)), Sk)
    Sk[17] = [[-1.0, 0.0], [0.0, 1.0]]
    with pytest.raises(np.linalg.LinAlgError):
        nl.nis(rng.normal(size=(200, 2)), Sk)


def test_symmetry_has_one_stated_tolerance():
    """S is a covariance when max |S - S^T| <= 1e-10 max |S| (SYMMETRY_RTOL): an asymmetry of 1e-12
    relative (rounding) passes, 1e-8 is refused, for one S and for a stack."""
    assert nl.SYMMETRY_RTOL == 1e-10
    S = np.array([[4.0, 1.0], [1.0 + 4e-12, 2.0]])
    assert nl.nis([1.0, 1.0], S) == pytest.approx(np.array([1.0, 1.0]) @ np.linalg.solve(S, [1, 1]))
    S[1, 0] = 1.0 + 4e-8
    with pytest.raises(np.linalg.LinAlgError, match="symmetric"):
        nl.nis([1.0, 1.0], S)
    with pytest.raises(np.linalg.LinAlgError, match="symmetric"):
        nl.nis(np.ones((3, 2)), np.stack([np.eye(2), S, np.eye(2)]))


def test_non_finite_innovations_are_refused():
    """A NaN innovation is a ValueError, not a NaN NIS."""
    with pytest.raises(ValueError, match="finite"):
        nl.nis([1.0, np.nan], np.eye(2))


def test_eight_innovation_whiteness(lesson):
    """Chapter 0: products sum 0.4413, squares 0.6890, rho1 = 0.6405 against 0.6930: white."""
    y8 = np.array([31, 28, 33, 25, -30, -27, -31, -29]) / 100.0
    lag1 = sum(a * b for a, b in zip(y8[1:], y8[:-1], strict=True))
    lesson.agrees(lag1, "0.4413", "sum of lag-1 products")
    lesson.agrees(sum(v * v for v in y8), "0.6890", "sum of squares")
    out = nl.whiteness(y8)
    assert type(out) is nl.Whiteness
    lesson.agrees(out.rho1, "0.6405", "rho1")
    lesson.agrees(out.threshold, "0.6930", "Bartlett threshold, N = 8")
    assert out.is_white is True
    lesson.agrees(out.rho1 / (1 / np.sqrt(8)), "1.81", "rho1 in noise-floor units")


def test_ar1_whiteness_printouts(lesson):
    """Chapter 0: AR(1), phi = 0.64, seed 0, scaled by 0.30: (0.6917, 0.1386, False); then 200
    white draws from the same generator: (-0.0368, 0.1386, True)."""
    rng = np.random.default_rng(0)
    phi, N = 0.64, 200
    kicks = rng.standard_normal(N) * np.sqrt(1 - phi ** 2)
    kicks[0] = 0.0                                   # the chain starts at exactly 0
    v = lfilter([1.0], [1.0, -phi], kicks)           # v_k = phi v_(k-1) + kick_k
    out = nl.whiteness(0.30 * v)
    lesson.agrees(out.rho1, "0.6917", "AR(1) rho1")
    lesson.agrees(out.threshold, "0.1386", "threshold, N = 200")
    assert out.is_white is False
    out = nl.whiteness(rng.standard_normal(200))
    lesson.agrees(out.rho1, "\u22120.0368", "white-noise rho1")
    assert out.is_white is True


def test_whiteness_vec_tests_the_whitened_components():
    """whiteness_vec equals whiteness() of each column of the whitened innovations."""
    rng = np.random.default_rng(8)
    S = np.array([[2.0, 1.2], [1.2, 1.0]])
    Y = rng.multivariate_normal([0, 0], S, size=150)
    out = nl.whiteness_vec(Y, S)
    assert type(out) is nl.VectorWhiteness
    U = np.linalg.solve(cholesky(S, lower=True), Y.T).T
    for j in range(2):
        one = nl.whiteness(U[:, j])
        assert out.rho1[j] == pytest.approx(one.rho1, rel=1e-10)
        assert out.threshold == one.threshold and out.is_white[j] == one.is_white


def test_gate_batch(lesson):
    """Chapter 5, worked example 5: S = diag(0.04, 0.01); y = (0.30, 0.05) -> u = (1.5, 0.5),
    d2 = 2.50 < 5.991 kept; y = (0.60, 0.05) -> 9.25 rejected.  Random batches against LU solves
    and the chi2 quantile."""
    d2, keep = nl.gate_batch([[0.30, 0.05], [0.60, 0.05]], np.diag([0.04, 0.01]))
    lesson.agrees(d2[0], "2.50", "d2 of the kept innovation")
    lesson.agrees(d2[1], "9.25", "d2 of the rejected innovation")
    assert keep.tolist() == [True, False]
    lesson.agrees(chi2.ppf(0.95, 2), "5.991", "2-D 95 % gate")
    rng = np.random.default_rng(12)
    for m in (1, 3):
        Y, S = rng.normal(size=(500, m)) * 2, random_spd(rng, m)
        d2, keep = nl.gate_batch(Y, S, p=0.99)
        ref = np.array([y @ np.linalg.solve(S, y) for y in Y])
        assert d2 == pytest.approx(ref, rel=1e-10)
        assert keep.tolist() == (ref < chi2.ppf(0.99, m)).tolist()
