"""course.numerics.propagation against oracles that do not share its code.

Finite differences for the Jacobian, Monte Carlo for the propagated moments,
the rotation identity, trace and determinant invariants, the closed-form mean
r cos(theta) exp(-sigma^2/2), and the float64 Joseph update of wls_lab.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from course.numerics import propagation as pr

POINTS = [(10.0, math.radians(30.0)), (3.0, -1.2), (25.0, 2.5), (0.5, 0.0)]


@pytest.mark.parametrize("r, b", POINTS)
def test_jacobian_matches_central_differences(r, b):
    h = 1e-6
    num = np.empty((2, 2))
    num[:, 0] = (pr.polar_to_xy(r + h, b) - pr.polar_to_xy(r - h, b)) / (2 * h)
    num[:, 1] = (pr.polar_to_xy(r, b + h) - pr.polar_to_xy(r, b - h)) / (2 * h)
    assert np.allclose(pr.jacobian_polar(r, b), num, rtol=0, atol=1e-7 * max(1.0, r))


@pytest.mark.parametrize("r, b", POINTS)
def test_propagation_equals_the_rotated_diagonal(r, b):
    """J = Rot(b) diag(1, r), so J diag(sr^2, sb^2) J^T = Rot diag(sr^2, (r sb)^2) Rot^T."""
    sr, sb = 0.07, 0.01
    lin = pr.propagate(pr.polar_covariance(sr, sb), pr.jacobian_polar(r, b))
    assert np.allclose(lin, pr.rotated_covariance(r, b, sr, sb), rtol=1e-12, atol=1e-15)
    # rotation invariants: trace and determinant of the polar-to-metric diagonal
    assert math.isclose(np.trace(lin), sr ** 2 + (r * sb) ** 2, rel_tol=1e-12)
    assert math.isclose(np.linalg.det(lin), (sr * r * sb) ** 2, rel_tol=1e-9)


def test_lesson_drill_trace_and_determinant():
    """r = 10 m, theta = 0.5 rad, 2 cm, 5 mrad: trace 2.9e-3, det 1.0e-6 (Chapter 5 drill)."""
    lin = pr.propagate(pr.polar_covariance(0.02, 0.005), pr.jacobian_polar(10.0, 0.5))
    assert math.isclose(np.trace(lin), 0.02 ** 2 + 0.05 ** 2, rel_tol=1e-12)
    assert math.isclose(np.linalg.det(lin), (0.02 * 0.05) ** 2, rel_tol=1e-9)


def test_linear_propagation_agrees_with_monte_carlo_for_small_noise():
    """At 2 cm / 5 mrad the map is linear over one sigma: MC covariance within sampling error."""
    r, b, sr, sb, n = 10.0, 0.5, 0.02, 0.005, 400_000
    X = pr.push_through(r, b, sr, sb, n, seed=11)
    _, C = pr.sample_moments(X)
    lin = pr.propagate(pr.polar_covariance(sr, sb), pr.jacobian_polar(r, b))
    # relative SE of a variance is sqrt(2/n) = 0.22 %; allow 4 SE plus the 0.25 % curvature term
    scale = np.sqrt(np.outer(np.diag(lin), np.diag(lin)))
    assert np.all(np.abs(C - lin) / scale < 4 * math.sqrt(2 / n) + 3e-3)


@pytest.mark.parametrize("deg", [2.0, 10.0, 25.0, 40.0])
def test_exact_mean_is_the_bearing_shrinkage(deg):
    """E[r cos b] = r cos(b0) exp(-s^2/2): checked against 400k samples within 4 SE."""
    r, b, sr, sb = 10.0, math.radians(30.0), 0.10, math.radians(deg)
    X = pr.push_through(r, b, sr, sb, 400_000, seed=5)
    m, C = pr.sample_moments(X)
    se = np.sqrt(np.diag(C) / X.shape[0])
    exact = pr.exact_mean_polar(r, b, sb)
    assert np.all(np.abs(m - exact) < 4 * se)
    assert math.isclose(exact[0], r * math.cos(b) * math.exp(-sb ** 2 / 2), rel_tol=1e-14)


@pytest.mark.parametrize("deg", [2.0, 10.0, 25.0])
def test_exact_covariance_against_monte_carlo(deg):
    r, b, sr, sb = 10.0, math.radians(30.0), 0.10, math.radians(deg)
    X = pr.push_through(r, b, sr, sb, 400_000, seed=9)
    _, C = pr.sample_moments(X)
    E = pr.exact_cov_polar(r, b, sr, sb)
    scale = np.sqrt(np.outer(np.diag(E), np.diag(E)))
    assert np.all(np.abs(C - E) / scale < 0.012)        # ~5 SE of a variance at this n
    # and it tends to the linearised answer as the bearing noise vanishes
    tiny = pr.exact_cov_polar(r, b, sr, 1e-5)
    lin = pr.propagate(pr.polar_covariance(sr, 1e-5), pr.jacobian_polar(r, b))
    assert np.allclose(tiny, lin, rtol=1e-6, atol=1e-12)


def test_ellipse_axes_closed_form_2x2():
    """Eigenvalues of [[a, c], [c, d]] are (t +- sqrt(t^2 - 4 det)) / 2 -- the hand route."""
    S = np.array([[10.0, 11.0], [11.0, 13.0]])
    t, d = 23.0, 9.0
    lam = np.array([(t + math.sqrt(t * t - 4 * d)) / 2, (t - math.sqrt(t * t - 4 * d)) / 2])
    axes, angle = pr.ellipse_axes(S)
    assert np.allclose(axes, np.sqrt(lam), rtol=1e-12)
    assert math.isclose(math.tan(angle), (lam[0] - 10.0) / 11.0, rel_tol=1e-12)
    axes95, _ = pr.ellipse_axes(S, k=pr.chi2_radius(0.95, 2))
    assert np.allclose(axes95, math.sqrt(-2 * math.log(0.05)) * np.sqrt(lam), rtol=1e-9)


@pytest.mark.parametrize("angle", [-1.2, -0.3, 0.0, 0.4, 1.5])
def test_ellipse_of_a_rotated_diagonal_recovers_its_angle(angle):
    c, s = math.cos(angle), math.sin(angle)
    Rot = np.array([[c, -s], [s, c]])
    axes, got = pr.ellipse_axes(Rot @ np.diag([9.0, 1.0]) @ Rot.T)
    assert np.allclose(axes, [3.0, 1.0])
    assert math.isclose(got, angle, abs_tol=1e-12)


def test_chi2_radius_and_mass_closed_forms_in_two_dimensions():
    """For m = 2 the CDF is 1 - exp(-c/2) (no SciPy needed to check SciPy)."""
    for p in (0.5, 0.9, 0.95, 0.99):
        assert math.isclose(pr.chi2_radius(p, 2), math.sqrt(-2 * math.log(1 - p)), rel_tol=1e-10)
    assert math.isclose(pr.mass_inside(1.0, 2), 1 - math.exp(-0.5), rel_tol=1e-12)
    assert math.isclose(pr.mass_inside(1.0, 1), math.erf(1 / math.sqrt(2)), rel_tol=1e-12)


def test_sample_moments_is_bessel_corrected():
    X = np.array([[2, 3], [4, 7], [6, 7], [8, 11], [10, 12]], dtype=float)
    m, C = pr.sample_moments(X)
    assert np.allclose(m, [6, 8])
    assert np.allclose(C, np.cov(X.T, ddof=1))
    assert np.allclose(C, [[10, 11], [11, 13]])


def test_joseph_update_matches_wls_lab_and_the_information_form():
    from wls_lab import kalman_update

    rng = np.random.default_rng(3)
    A = rng.standard_normal((4, 4))
    P = A @ A.T + np.eye(4)
    H = rng.standard_normal((2, 4))
    R = np.diag([0.3, 0.05])
    K = pr.kalman_gain(P, H, R)
    _, P_lab = kalman_update(np.zeros(4), P, np.zeros(2), H, R)
    assert np.allclose(pr.update_joseph(P, K, H, R), P_lab, rtol=1e-12, atol=1e-12)
    assert np.allclose(pr.update_naive(P, K, H), P_lab, rtol=1e-10, atol=1e-12)
    # information form: (P^-1 + H^T R^-1 H)^-1, by solves only
    Lam = np.linalg.solve(P, np.eye(4)) + H.T @ np.linalg.solve(R, H)
    assert np.allclose(np.linalg.solve(Lam, np.eye(4)), P_lab, rtol=1e-9)


def test_joseph_is_the_true_error_covariance_for_a_suboptimal_gain():
    """e+ = (I - K H) e - K v exactly, so Cov(e+) is the Joseph form for any K; checked by MC."""
    rng = np.random.default_rng(8)
    P = np.array([[2.0, 0.6], [0.6, 1.0]])
    H = np.array([[1.0, 0.0]])
    R = np.array([[0.5]])
    K = pr.kalman_gain(P, H, R) * 1.5                          # deliberately wrong gain
    n = 400_000
    e = rng.standard_normal((n, 2)) @ np.linalg.cholesky(P).T
    v = rng.standard_normal((n, 1)) * math.sqrt(0.5)
    e_plus = e @ (np.eye(2) - K @ H).T - v @ K.T
    _, C = pr.sample_moments(e_plus)
    J = pr.update_joseph(P, K, H, R)
    assert np.allclose(C, J, rtol=0.015, atol=0.005)
    assert not np.allclose(pr.update_naive(P, K, H), J, rtol=0.05)


def test_float32_inputs_stay_float32():
    P = np.eye(2, dtype=np.float32)
    H = np.array([[1.0, 0.0]], dtype=np.float32)
    R = np.array([[0.1]], dtype=np.float32)
    K = pr.kalman_gain(P, H, R)
    assert K.dtype == np.float32
    assert pr.update_naive(P, K, H).dtype == np.float32
    assert pr.update_joseph(P, K, H, R).dtype == np.float32


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError):
        pr.propagate(np.eye(2), np.ones((2, 3)))
    with pytest.raises(ValueError):
        pr.polar_covariance(0.0, 0.1)
    with pytest.raises(ValueError):
        pr.ellipse_axes(np.eye(3))


def test_prediction_radius_covers_new_draws_and_tends_to_chi2():
    """Hotelling's prediction radius: seeded coverage at n = 5, and the chi-square limit."""
    import math

    import numpy as np

    from course.numerics.propagation import chi2_radius, prediction_radius

    rng = np.random.default_rng(99)
    trials, n = 40_000, 5
    X = rng.standard_normal((trials, n + 1, 2))
    mu = X[:, :n].mean(axis=1)
    D = X[:, :n] - mu[:, None, :]
    C = np.einsum("tni,tnj->tij", D, D) / (n - 1)
    d = X[:, n] - mu
    d2 = np.einsum("ti,ti->t", d, np.linalg.solve(C, d[..., None])[..., 0])
    cover = np.mean(d2 <= prediction_radius(0.95, 2, n) ** 2)
    assert abs(cover - 0.95) < 4 * math.sqrt(0.95 * 0.05 / trials)
    assert abs(prediction_radius(0.95, 2, 100_000) - chi2_radius(0.95, 2)) < 1e-3
