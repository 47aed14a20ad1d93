"""Public checks for irls_lab: kernels, scale, IRLS, consensus and the bench's instruments.

A self-check, not the grade.  The hidden suite checks every function more
widely: shapes and dtypes, r = 0, bad inputs, randomised problems against a
library optimiser, the trace, and the instruments on other data.
"""

import numpy as np
import pytest

from irls_lab import (
    BENCH_OUTLIER,
    bench_points,
    cauchy_psi,
    cauchy_rho,
    cauchy_weight,
    four_points,
    frozen_offset,
    huber_psi,
    huber_rho,
    huber_weight,
    irls,
    line_design,
    lmeds_line,
    mad_sigma,
    shares,
    weight_health,
    weighted_lstsq,
)

R3 = np.array([0.5, 2.0, 10.0])


def test_the_three_costs_at_three_residuals():
    """delta = c = 1 at r = 0.5, 2, 10: Huber rho 0.125/1.5/9.5, psi capped at 1; Cauchy psi 0.4/0.4/0.099."""  # noqa: E501  (a check's name is its docstring's first line)
    assert huber_rho(R3, 1.0) == pytest.approx([0.125, 1.5, 9.5]), (
        "Huber is r^2/2 inside, delta(|r| - delta/2) outside")
    assert huber_psi(R3, 1.0) == pytest.approx([0.5, 1.0, 1.0]), "Huber's pull is capped at delta"
    assert huber_weight(R3, 1.0) == pytest.approx([1.0, 0.5, 0.1]), "w = min(1, delta / |r|)"
    assert cauchy_rho(R3, 1.0) == pytest.approx(0.5 * np.log1p(R3 ** 2)), "(c^2/2) log(1 + (r/c)^2)"
    assert cauchy_psi(R3, 1.0) == pytest.approx([0.4, 0.4, 10 / 101]), "Cauchy's pull redescends"
    assert cauchy_weight(R3, 1.0) == pytest.approx([0.8, 0.2, 1 / 101])


def test_weights_are_psi_over_r_and_one_at_zero():
    """w(0) = 1 with no NaN and no warning; elsewhere w = psi / r, and psi is the slope of rho."""
    with np.errstate(all="raise"):
        assert huber_weight(0.0, 1.345) == 1.0 and cauchy_weight(0.0, 2.3849) == 1.0
    r = np.linspace(-6.0, 6.0, 24)                  # avoids 0 and the Huber kink
    h = 1e-6
    for rho, psi, w, tune in ((huber_rho, huber_psi, huber_weight, 1.345),
                              (cauchy_rho, cauchy_psi, cauchy_weight, 2.3849)):
        # np.asarray: this check judges the numbers (the return type is the hidden suite's)
        slope = (np.asarray(rho(r + h, tune)) - np.asarray(rho(r - h, tune))) / (2 * h)
        assert psi(r, tune) == pytest.approx(slope, abs=1e-6), f"{psi.__name__} must be d rho / dr"
        assert w(r, tune) == pytest.approx(np.asarray(psi(r, tune)) / r, rel=1e-12), (
            f"{w.__name__} must be psi / r")


def test_mad_scale_of_the_contaminated_fit():
    """Residuals (-1.4, 0.7, 2.8, -2.1): median -0.35, MAD 1.40, sigma_hat = 1.4826 x 1.40 = 2.076."""  # noqa: E501  (a check's name is its docstring's first line)
    assert round(mad_sigma([-1.4, 0.7, 2.8, -2.1]), 3) == 2.076, "1.4826 x median(|r - median(r)|)"


def test_one_weight_swings_the_line():
    """(0,1), (1,3), (2,4) with weights (1, 1, 0.01): the fit moves to (1.0095, 1.9714)."""
    theta = weighted_lstsq(line_design([0.0, 1.0, 2.0]), [1.0, 3.0, 4.0], [1.0, 1.0, 0.01])
    assert theta == pytest.approx([1.06 / 1.05, 2.07 / 1.05], abs=1e-9)


def test_consensus_then_cauchy_recovers_the_line():
    """LMedS picks (1, 2) on the four points; Cauchy (c = 1) from there: (1.0892, 1.8662), then ~(1.100, 1.848)."""  # noqa: E501  (a check's name is its docstring's first line)
    x, z = four_points()
    start = lmeds_line(x, z)
    assert start == pytest.approx([1.0, 2.0], abs=1e-12), (
        f"the pairs among the three good points all give z = 1 + 2x; got {start}")
    fit = irls(line_design(x), z, "cauchy", 1.0, theta0=start, scale=1.0)
    assert fit.theta_trace.shape == (fit.sweeps, 2) and fit.sum_w_trace.shape == (fit.sweeps,)
    assert fit.theta_trace[0] == pytest.approx([6.84 / 6.28, 11.72 / 6.28], abs=1e-9), (
        "the first reweight gives the outlier w = 1/50 and solves [[3.02, 3.06], [3.06, 5.18]]")
    assert fit.converged and fit.theta == pytest.approx([1.100, 1.848], abs=5e-4)
    assert fit.scale == 1.0, "a fixed scale is reported as given"
    assert fit.w[3] < 0.03, "the bad association should end down-weighted"


def test_huber_from_least_squares_stays_wrong():
    """Four points, Huber delta = 1 from the OLS start: the slope stays negative sweep after sweep."""  # noqa: E501  (a check's name is its docstring's first line)
    x, z = four_points()
    fit = irls(line_design(x), z, "huber", 1.0, scale=1.0)
    assert fit.theta_trace[0] == pytest.approx([2.251765, -0.075294], abs=1e-6), (
        "first reweight from (2.4, -0.1) with w = (1/1.4, 1, 1/2.8, 1/2.1)")
    assert np.all(fit.theta_trace[:, 1] < 0), "masking: bounded influence cannot undo this start"


def test_the_bench_huber_fit_and_its_share_of_pull():
    """Bench, Huber delta = 1 from OLS: (1.064177, 1.989727) after 8 solves; outlier shares 0.18756 / 0.18483."""  # noqa: E501  (a check's name is its docstring's first line)
    x, z = bench_points()
    H = line_design(x)
    fit = irls(H, z, "huber", 1.0, scale=1.0, iters=40, tol=1e-12)
    assert fit.theta == pytest.approx([1.064177, 1.989727], abs=5e-7)
    assert fit.sweeps == 8, (
        f"the loop settles to 1e-12 on its 8th weighted solve; took {fit.sweeps}")
    assert fit.w.sum() == pytest.approx(13 + 1 / 13.2719, abs=1e-4), (
        "13 inliers at 1, the outlier at delta/|r|")
    s = shares(H, z, fit.theta, "huber", 1.0)
    assert s.shape == (14, 2) and s.sum(axis=0) == pytest.approx([1.0, 1.0])
    assert s[BENCH_OUTLIER] == pytest.approx([0.18756, 0.18483], abs=5e-6)


def test_past_delta_the_huber_fit_freezes():
    """The Huber fit minus the fit without point 6 equals the closed form delta * sign(r_k) * G^-1 h_k."""  # noqa: E501  (a check's name is its docstring's first line)
    x, z = bench_points()
    H = line_design(x)
    dtheta, holds = frozen_offset(H, z, BENCH_OUTLIER, 1.0)
    keep = np.arange(14) != BENCH_OUTLIER
    inliers = weighted_lstsq(H[keep], z[keep], np.ones(13))
    huber = irls(H, z, "huber", 1.0, scale=1.0, iters=100, tol=1e-13).theta
    assert holds, "at delta = 1 every inlier sits inside delta and the outlier outside"
    assert huber - inliers == pytest.approx(dtheta, abs=1e-9), (
        f"the outlier acts as a constant force delta at its own x; expected {dtheta}")
    assert dtheta == pytest.approx([-0.092416, 0.003080], abs=1e-6)


def test_weight_health_of_the_frozen_huber_fit():
    """Thirteen weights of 1 and one of 0.0753: mean 0.934, 1 of 14 down-weighted, as expected."""
    h = weight_health([1.0] * 13 + [0.0753], expected_outlier_rate=1 / 14)
    assert h.mean_weight == pytest.approx(13.0753 / 14)
    assert h.frac_downweighted == pytest.approx(1 / 14) and h.looks_right is True


def test_the_mad_scale_is_re_estimated_and_whitens_the_final_residuals():
    """Bench, Huber 1.345 with scale="mad": the reported scale is the MAD of the final residuals, and w their Huber weights."""  # noqa: E501  (a check's name is its docstring's first line)
    x, z = bench_points()
    H = line_design(x)
    fit = irls(H, z, "huber", 1.345, scale="mad", iters=200, tol=1e-12)
    r = z - H @ fit.theta
    assert fit.converged, "200 sweeps are plenty for the bench to settle to 1e-12"
    assert fit.scale == pytest.approx(mad_sigma(r), rel=1e-9), (
        "scale='mad' re-estimates s from the residuals at the current estimate, every sweep")
    assert fit.w == pytest.approx(huber_weight(r / fit.scale, 1.345), rel=1e-9), (
        "the weights are weight(r / s, tune) at the final estimate")
