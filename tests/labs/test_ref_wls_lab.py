"""The wls_lab reference against independent solvers and the lesson's printed numbers.

Oracles: numpy.linalg.lstsq / scipy.linalg.lstsq (SVD) on explicitly
whitened and stacked systems, closed forms of the scalar examples, and
exact rational arithmetic.  Lesson numbers cite Chapter 2 (and Chapter 5).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

import wls_lab as wl

H3 = np.ones((3, 1))
Z3 = np.array([10.20, 9.80, 12.00])
SIG3 = np.array([0.10, 0.10, 1.00])


def whitened_lstsq(H, z, sigma, x0=None, sigma0=None):
    """Oracle: divide rows by sigma, append prior rows, solve by SVD (scipy.linalg.lstsq)."""
    A, b = H / sigma[:, None], z / sigma
    if x0 is not None:
        A = np.concatenate([A, np.eye(len(x0)) / sigma0[:, None]])
        b = np.concatenate([b, x0 / sigma0])
    return scipy.linalg.lstsq(A, b)[0]


def test_three_sensors_ols_wls_map(lesson):
    """Chapter 2, worked example 1: OLS 10.667; WLS 10.010, sigma 0.0705; MAP 9.954, sigma 0.0665
    (closed forms 32/3, 2012/201 and sqrt(1/201), 2249.5/226 and sqrt(1/226))."""
    x, _ = wl.wls(H3, Z3)
    lesson.agrees(x[0], "10.667", "OLS")
    assert x[0] == pytest.approx(32 / 3, rel=1e-14)
    x, P = wl.wls(H3, Z3, R=np.diag(SIG3 ** 2))
    lesson.agrees(x[0], "10.010", "WLS")
    lesson.agrees(np.sqrt(P[0, 0]), "0.0705", "WLS sigma")
    lesson.agrees(P[0, 0], "0.004975", "WLS variance")
    assert x[0] == pytest.approx(2012 / 201, rel=1e-14)
    x, P = wl.wls(H3, Z3, R=SIG3 ** 2, x0=[9.50], P0=[[0.04]])
    lesson.agrees(x[0], "9.954", "MAP")
    lesson.agrees(np.sqrt(P[0, 0]), "0.0665", "MAP sigma")
    assert x[0] == pytest.approx(2249.5 / 226, rel=1e-14)
    assert P[0, 0] == pytest.approx(1 / 226, rel=1e-13)
    x2, P2 = wl.wls_sqrt(H3, Z3, SIG3, x0=[9.50], sigma0=[0.20])
    assert x2 == pytest.approx(x, rel=1e-14) and P2 == pytest.approx(P, rel=1e-12)


def test_three_point_line_and_its_covariance(lesson):
    """Chapter 2, worked example 2: (1.1667, 1.5000); sigma_hat^2 = SSR / (3 - 2) = 0.16667;
    Cov = sigma_hat^2 (H^T H)^-1 = [[0.13889, -0.08333], [-0.08333, 0.08333]]; sigma_a 0.373,
    sigma_b 0.289, correlation -0.77; with w = (1, 1, 0.01): (1.0095, 1.9714)."""
    H = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]])
    z = np.array([1.0, 3.0, 4.0])
    x, P = wl.wls(H, z)
    for v, p in zip(x, ("1.1667", "1.5000"), strict=True):
        lesson.agrees(v, p, "line fit")
    r = z - H @ x
    assert r.sum() == pytest.approx(0.0, abs=1e-14), (
        "residuals of a model with an intercept sum to 0")
    s2 = r @ r / (3 - 2)
    lesson.agrees(s2, "0.16667", "sigma_hat^2")
    assert P == pytest.approx(np.array([[5.0, -3.0], [-3.0, 3.0]]) / 6, abs=1e-14)   # (1/6) adj
    cov = s2 * P
    printed = ("0.13889", "\u22120.08333", "\u22120.08333", "0.08333")
    for v, p in zip(cov.ravel(), printed, strict=True):
        lesson.agrees(v, p, "parameter covariance")
    lesson.agrees(np.sqrt(cov[0, 0]), "0.373", "sigma_a")
    lesson.agrees(np.sqrt(cov[1, 1]), "0.289", "sigma_b")
    lesson.agrees(cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]), "\u22120.77", "correlation")
    x_w, _ = wl.wls(H, z, R=[1.0, 1.0, 100.0])
    for v, p in zip(x_w, ("1.0095", "1.9714"), strict=True):
        lesson.agrees(v, p, "down-weighted line")
    exact = [Fraction(106, 105), Fraction(207, 105)]          # (1.06, 2.07) / 1.05
    assert x_w == pytest.approx([float(v) for v in exact], abs=1e-13)


def test_wls_against_svd_on_random_problems():
    """Random problems: wls (information form) and wls_sqrt (QR) equal an SVD solve of the
    whitened, stacked system; covariances equal (A^T A)^-1 from the SVD."""
    rng = np.random.default_rng(21)
    for m, n in ((5, 2), (30, 4), (120, 6)):
        H, z = rng.normal(size=(m, n)), rng.normal(size=m)
        sigma, x0, sigma0 = rng.uniform(0.2, 2.0, m), rng.normal(size=n), rng.uniform(0.5, 3, n)
        ref = whitened_lstsq(H, z, sigma, x0, sigma0)
        xa, Pa = wl.wls(H, z, R=sigma ** 2, x0=x0, P0=np.diag(sigma0 ** 2))
        xb, Pb = wl.wls_sqrt(H, z, sigma, x0=x0, sigma0=sigma0)
        assert xa == pytest.approx(ref, abs=1e-10) and xb == pytest.approx(ref, abs=1e-10)
        A = np.concatenate([H / sigma[:, None], np.eye(n) / sigma0[:, None]])
        _, s, Vt = np.linalg.svd(A, full_matrices=False)
        cov = (Vt.T / s ** 2) @ Vt
        assert Pa == pytest.approx(cov, abs=1e-10) and Pb == pytest.approx(cov, abs=1e-10)


def test_full_R_is_whitened_by_its_factor():
    """A correlated R: wls equals the SVD solve of L^-1 H, L^-1 z with L = chol(R)."""
    rng = np.random.default_rng(22)
    H, z = rng.normal(size=(8, 3)), rng.normal(size=8)
    B = rng.normal(size=(8, 8))
    R = B @ B.T + 8 * np.eye(8)
    L = np.linalg.cholesky(R)
    ref = scipy.linalg.lstsq(scipy.linalg.solve_triangular(L, H, lower=True),
                             scipy.linalg.solve_triangular(L, z, lower=True))[0]
    assert wl.wls(H, z, R=R)[0] == pytest.approx(ref, abs=1e-11)


def test_kalman_update_is_map(lesson):
    """Chapter 5: prior 0 +- 1, z = 4 +- 0.5: K = 0.8, x = 3.2, P = 0.20 (sigma 0.447) by both
    routes; random multi-dimensional problems agree with wls's MAP to 1e-10."""
    x, P = wl.kalman_update([0.0], [[1.0]], [4.0], [[1.0]], [[0.25]])
    lesson.agrees(x[0], "3.2", "posterior mean")
    lesson.agrees(P[0, 0], "0.20", "posterior variance")
    lesson.agrees(np.sqrt(P[0, 0]), "0.447", "posterior sigma")
    rng = np.random.default_rng(23)
    for n, m in ((2, 1), (3, 4), (6, 3)):
        B = rng.normal(size=(n, n))
        P0 = B @ B.T + np.eye(n)
        C = rng.normal(size=(m, m))
        R = C @ C.T + np.eye(m)
        H, x0, z = rng.normal(size=(m, n)), rng.normal(size=n), rng.normal(size=m)
        xk, Pk = wl.kalman_update(x0, P0, z, H, R)
        xm, Pm = wl.wls(H, z, R=R, x0=x0, P0=P0)
        assert xk == pytest.approx(xm, abs=1e-10) and Pk == pytest.approx(Pm, abs=1e-10)
        assert np.array_equal(Pk, Pk.T)


def test_square_root_form_keeps_digits_the_normal_equations_lose():
    """An 11-column Vandermonde design, kappa(H) ~ 2e7, exact data: QR (wls_sqrt) recovers the
    coefficients to ~1e-8 like an SVD solve; the normal equations work at kappa^2 ~ 4e14 and
    lose about seven more digits (Chapter 2's conditioning row, measured)."""
    t = np.linspace(0.0, 1.0, 60)
    H = np.vander(t, 11, increasing=True)
    assert 1e7 < np.linalg.cond(H) < 1e8
    x_true = np.arange(1.0, 12.0)
    z = H @ x_true
    err_svd = np.max(np.abs(scipy.linalg.lstsq(H, z)[0] - x_true))
    err_qr = np.max(np.abs(wl.wls_sqrt(H, z, 1.0)[0] - x_true))
    err_normal = np.max(np.abs(wl.wls(H, z)[0] - x_true))
    assert err_svd < 1e-7 and err_qr < 1e-7
    assert err_normal > 1e4 * err_qr, (err_normal, err_qr)


@pytest.mark.parametrize("solver", ["wls", "wls_sqrt"])
def test_rank_deficient_design_raises(solver):
    """Duplicate columns leave a direction unobserved: LinAlgError, not a 1e15 covariance."""
    H = np.array([[1.0, 2.0], [1.0, 2.0], [2.0, 4.0]])
    z = np.array([3.0, 3.0, 6.0])
    with pytest.raises(np.linalg.LinAlgError):
        wl.wls(H, z) if solver == "wls" else wl.wls_sqrt(H, z, 1.0)


def test_a_prior_fixes_the_gauge():
    """The same rank-deficient design with a prior on every state is solvable (MAP is well
    posed)."""
    H = np.array([[1.0, 2.0], [1.0, 2.0]])
    x, P = wl.wls(H, [3.0, 3.0], R=None, x0=[0.0, 0.0], P0=[1.0, 1.0])
    ref = whitened_lstsq(H, np.array([3.0, 3.0]), np.ones(2), np.zeros(2), np.ones(2))
    assert x == pytest.approx(ref, abs=1e-12) and np.all(np.linalg.eigvalsh(P) > 0)


def test_input_errors():
    """Shape mismatches are ValueErrors naming shapes; a non-PD R is a LinAlgError."""
    with pytest.raises(ValueError, match=r"\(3,\)"):
        wl.wls(np.ones((3, 1)), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"\(3,\)"):
        wl.wls_sqrt(np.ones((3, 1)), [1.0, 2.0, 3.0], [1.0, 1.0])
    with pytest.raises(ValueError):
        wl.wls(np.ones((3, 1)), [1.0, 2.0, 3.0], x0=[0.0])           # prior without P0
    with pytest.raises(np.linalg.LinAlgError):
        wl.wls(np.ones((2, 1)), [1.0, 2.0], R=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(np.linalg.LinAlgError):
        wl.kalman_update([0.0, 0.0], [[1.0, 0.5], [0.4, 1.0]], [1.0], [[1.0, 0.0]], 1.0)


def test_symmetry_has_one_stated_tolerance():
    """R, P0 and P are covariances when max |C - C^T| <= 1e-10 max |C_ii| (SYMMETRY_RTOL): rounding
    (1e-13 relative) passes, 1e-8 is a LinAlgError, in wls and in kalman_update alike."""
    assert wl.SYMMETRY_RTOL == 1e-10
    H, z = np.eye(2), np.array([1.0, 2.0])
    C = np.array([[2.0, 0.5], [0.5 + 2e-13, 1.0]])
    x, _ = wl.wls(H, z, R=C)
    assert x == pytest.approx(z, abs=1e-12)                  # square H: the data themselves
    x, _ = wl.kalman_update([0.0, 0.0], C, z, H, np.eye(2))
    C[1, 0] = 0.5 + 2e-8
    with pytest.raises(np.linalg.LinAlgError, match="symmetric"):
        wl.wls(H, z, R=C)
    with pytest.raises(np.linalg.LinAlgError, match="symmetric"):
        wl.kalman_update([0.0, 0.0], C, z, H, np.eye(2))


def test_non_finite_inputs_are_refused():
    """A NaN in H, z, x0 or sigma is a ValueError that names it; in a covariance a LinAlgError."""
    H, z = np.eye(2), np.array([1.0, 2.0])
    for bad in ((np.array([[1.0, np.nan], [0.0, 1.0]]), z), (H, np.array([1.0, np.inf]))):
        with pytest.raises(ValueError, match="finite"):
            wl.wls(*bad)
    with pytest.raises(ValueError, match="x0"):
        wl.wls(H, z, x0=[np.nan, 0.0], P0=np.eye(2))
    with pytest.raises(ValueError, match="sigma"):
        wl.wls_sqrt(H, z, [1.0, np.nan])
    with pytest.raises(np.linalg.LinAlgError):
        wl.wls(H, z, R=np.array([[1.0, 0.0], [0.0, np.nan]]))
