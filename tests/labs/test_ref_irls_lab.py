"""The irls_lab reference against independent oracles and the lesson's printed numbers.

Oracles: scipy.optimize.least_squares (loss='huber' / 'cauchy', whose
f_scale is delta or c), numpy.linalg.lstsq, scipy.stats, exact rational
arithmetic (fractions) for the hand-worked sweeps, and closed forms.
Lesson numbers are cited by chapter and judged to half a unit in their last
printed digit; where the lesson is wrong the test says so (``erratum``) and
keeps the correct value.
"""

from __future__ import annotations

import dataclasses
import re
from fractions import Fraction

import numpy as np
import pytest
from oracles import robust_fit
from scipy.optimize import fsolve
from scipy.stats import median_abs_deviation, norm

import irls_lab as il

X4, Z4 = il.four_points()
H4 = il.line_design(X4)
XB, ZB = il.bench_points()
HB = il.line_design(XB)
K = il.BENCH_OUTLIER
INLIERS = np.arange(14) != K


def scipy_fit(H, z, loss, f_scale, x0):
    """SciPy's robust fit, driven to convergence (tests/oracles.py): the oracle for a
    converged IRLS."""
    res = robust_fit(H, z, loss, f_scale, x0)
    assert res.success
    return res


def lstsq(H, z):
    return np.linalg.lstsq(H, z, rcond=None)[0]


def solve2_exact(w, x, z):
    """Weighted normal equations of a line, by Cramer's rule in exact rationals (hand route)."""
    w, x, z = ([Fraction(v).limit_denominator(10 ** 12) for v in seq] for seq in (w, x, z))
    m0 = sum(w)                                       # moments of the weighted abscissae
    m1 = sum(wi * xi for wi, xi in zip(w, x, strict=True))
    m2 = sum(wi * xi * xi for wi, xi in zip(w, x, strict=True))
    c0 = sum(wi * zi for wi, zi in zip(w, z, strict=True))
    c1 = sum(wi * xi * zi for wi, xi, zi in zip(w, x, z, strict=True))
    D = m0 * m2 - m1 ** 2
    return (m2 * c0 - m1 * c1) / D, (m0 * c1 - m1 * c0) / D


# --------------------------------------------------------------------------
# kernels
# --------------------------------------------------------------------------

# Chapter 3, worked example 2 (delta = c = 1): r -> Huber rho/psi/w, Cauchy rho/psi/w
CH3_TABLE = {
    0.5: ("0.125", "0.500", "1.000", "0.112", "0.400", "0.800"),
    2.0: ("1.500", "1.000", "0.500", "0.805", "0.400", "0.200"),
    10.0: ("9.500", "1.000", "0.100", "2.308", "0.099", "0.0099"),
}


@pytest.mark.parametrize("r", sorted(CH3_TABLE))
def test_kernel_table_of_chapter_3(lesson, r):
    """Chapter 3, worked example 2: every Huber and Cauchy entry of the three-residual table."""
    funcs = (il.huber_rho, il.huber_psi, il.huber_weight,
             il.cauchy_rho, il.cauchy_psi, il.cauchy_weight)
    for f, printed in zip(funcs, CH3_TABLE[r], strict=True):
        lesson.agrees(f(r, 1.0), printed, f"{f.__name__}({r}, 1)")


def test_kernels_match_their_closed_forms():
    """rho, psi and w against hand-written closed forms on a grid that includes 0 and the kink."""
    r = np.concatenate([np.linspace(-12, 12, 97), [0.0, 1.345, -1.345]])
    d, c = 1.345, 2.3849
    a = np.abs(r)
    assert il.huber_rho(r, d) == pytest.approx(np.where(a <= d, r * r / 2, d * a - d * d / 2),
                                               abs=1e-14)
    assert il.huber_psi(r, d) == pytest.approx(np.where(a <= d, r, d * np.sign(r)), abs=1e-14)
    assert il.huber_weight(r, d) == pytest.approx(np.where(a <= d, 1.0, d / np.where(a == 0, 1, a)),
                                                  abs=1e-15)
    assert il.cauchy_rho(r, c) == pytest.approx(c * c / 2 * np.log(1 + (r / c) ** 2), abs=1e-13)
    assert il.cauchy_psi(r, c) == pytest.approx(r * c * c / (c * c + r * r), abs=1e-14)
    assert il.cauchy_weight(r, c) == pytest.approx(c * c / (c * c + r * r), abs=1e-15)


def test_weights_at_zero_residual_are_one_without_warnings():
    """r = 0 is an ordinary event (a point on the line): w(0) = 1, no NaN, no division warning."""
    with np.errstate(all="raise"):
        for w, tune in ((il.huber_weight, 1.0), (il.cauchy_weight, 1.0)):
            assert w(0.0, tune) == 1.0
            out = w(np.zeros((3, 2)), tune)
            assert out.shape == (3, 2) and out.dtype == np.float64 and np.all(out == 1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf, np.nan, "1"])
def test_kernels_reject_a_bad_tuning_constant(bad):
    """delta or c must be a positive finite number: ValueError otherwise."""
    with pytest.raises(ValueError):
        il.huber_weight([1.0], bad)
    with pytest.raises(ValueError):
        il.cauchy_rho([1.0], bad)


def test_scalar_in_scalar_out():
    """A scalar residual gives a Python float; an array keeps its shape."""
    assert isinstance(il.huber_psi(3.0, 1.0), float)
    assert il.cauchy_psi(np.ones((2, 3)), 1.0).shape == (2, 3)


@pytest.mark.parametrize("name", ["l2", "huber", "cauchy"])
def test_kernel_records_hold_the_lab_functions(name):
    """KERNELS maps each name to its record; Huber's and Cauchy's records hold the graded functions,
    so an irls by name runs the student's kernels; get_kernel takes a name or a record."""
    k = il.KERNELS[name]
    assert k.name == name and il.get_kernel(name.upper()) is k and il.get_kernel(k) is k
    if name != "l2":
        for part in ("rho", "psi", "weight", "dpsi"):
            assert getattr(k, part) is getattr(il, f"{name}_{part}")
    assert k.tune == {"l2": None, "huber": "delta", "cauchy": "c"}[name]


def test_get_kernel_names_the_choices():
    """An unknown kernel is a ValueError that lists the known ones."""
    with pytest.raises(ValueError, match=r"\['cauchy', 'huber', 'l2'\]"):
        il.get_kernel("tukey")
    with pytest.raises(ValueError):
        il.get_kernel(3)


@pytest.mark.parametrize("name", ["l2", "huber", "cauchy"])
def test_each_record_states_its_values_at_zero_and_they_hold(name):
    """Each record's ``about`` states rho, psi, weight and psi' at r = 0 (0, 0, 1, 1 for every
    kernel
    here); the functions give exactly those values, alone and inside an array."""
    k = il.KERNELS[name]
    stated = dict(re.findall(r"(rho|psi'|psi|weight) = (\d+)", k.about.split("at r = 0:")[1]))
    assert stated == {"rho": "0", "psi": "0", "weight": "1", "psi'": "1"}
    with np.errstate(all="raise"):
        for part, key in (("rho", "rho"), ("psi", "psi"), ("weight", "weight"), ("dpsi", "psi'")):
            f = getattr(k, part)
            assert f(0.0, 1.3) == float(stated[key])
            assert f(np.array([0.0, -0.0, 2.0]), 1.3)[:2].tolist() == [float(stated[key])] * 2


@pytest.mark.parametrize("name, tune", [("l2", 1.0), ("huber", 1.345), ("cauchy", 2.3849),
                                        ("huber", 0.2), ("cauchy", 0.5)])
def test_record_derivatives_by_finite_differences(name, tune):
    """psi = rho' and psi' = dpsi by central differences (away from Huber's kink), weight = psi / r
    away from 0."""
    k = il.KERNELS[name]
    r = np.linspace(-9.7, 9.7, 61)
    r = r[(np.abs(np.abs(r) - tune) > 1e-3) & (r != 0)]
    h = 1e-6
    assert k.psi(r, tune) == pytest.approx((k.rho(r + h, tune) - k.rho(r - h, tune)) / (2 * h),
                                           abs=2e-7)
    assert k.dpsi(r, tune) == pytest.approx((k.psi(r + h, tune) - k.psi(r - h, tune)) / (2 * h),
                                            abs=2e-7)
    assert k.weight(r, tune) == pytest.approx(k.psi(r, tune) / r, rel=1e-13)


def test_record_limits_as_r_grows():
    """r -> inf: Huber's psi -> delta sign(r) while its weight and psi' -> 0; Cauchy's psi, weight
    and psi' -> 0 (psi' from below, like -(c/r)^2); l2 keeps weight 1 and psi = r."""
    r = np.array([1e3, 1e6, -1e9])
    d, c = 1.345, 2.3849
    assert il.HUBER.psi(r, d) == pytest.approx(d * np.sign(r), abs=0)
    assert il.HUBER.weight(r, d) == pytest.approx(d / np.abs(r), rel=1e-15)
    assert np.all(il.HUBER.dpsi(r, d) == 0.0)
    assert il.HUBER.rho(r, d) == pytest.approx(d * (np.abs(r) - d / 2), rel=1e-15)
    assert il.CAUCHY.psi(r, c) == pytest.approx(c * c / r, rel=1e-5)
    assert il.CAUCHY.weight(r, c) == pytest.approx((c / r) ** 2, rel=1e-5)
    assert np.all(il.CAUCHY.dpsi(r, c) < 0)
    assert il.CAUCHY.dpsi(r, c) == pytest.approx(-(c / r) ** 2, rel=1e-4)
    assert il.L2.weight(r, None).tolist() == [1.0] * 3 and il.L2.psi(r, None).tolist() == r.tolist()


@pytest.mark.parametrize("name", ["l2", "huber", "cauchy"])
def test_record_flags_describe_the_functions(name):
    """convex: psi' >= 0 everywhere; bounded: |psi| stops growing; redescending: psi -> 0 far
    out."""
    k = il.KERNELS[name]
    r = np.concatenate([np.linspace(-50, 50, 2001), [1e4, -1e6]])
    dp, psi = k.dpsi(r, 1.0), np.abs(k.psi(r, 1.0))
    assert k.convex == bool(np.all(dp >= 0))
    assert k.bounded == bool(psi[-1] <= 1.0 + 1e-12)
    assert k.redescending == bool(psi[-1] < 1e-5)


def test_cauchy_dpsi_is_w_times_2w_minus_1():
    """The identity basin_fold's Hessian once used: psi' = w (2 w - 1) for Cauchy."""
    r = np.linspace(-8, 8, 33)
    w = il.cauchy_weight(r, 1.7)
    assert il.cauchy_dpsi(r, 1.7) == pytest.approx(w * (2 * w - 1), rel=1e-13, abs=1e-16)


# --------------------------------------------------------------------------
# robust scale
# --------------------------------------------------------------------------

def test_mad_constant(lesson):
    """The 1.4826 is 1 / Phi^-1(0.75) (Chapter 3): computed, and checked against
    scipy.stats.norm."""
    assert il.MAD_TO_SIGMA == pytest.approx(1 / norm.ppf(0.75), rel=1e-14)
    lesson.agrees(il.MAD_TO_SIGMA, "1.4826", "MAD-to-sigma factor")


def test_mad_sigma_against_scipy():
    """mad_sigma equals scipy.stats.median_abs_deviation(scale='normal') on random data."""
    rng = np.random.default_rng(11)
    for n in (1, 2, 5, 14, 101):
        r = rng.standard_t(3, size=n) * 2.5
        assert il.mad_sigma(r) == pytest.approx(median_abs_deviation(r, scale="normal"), rel=1e-13)


def test_mad_sigma_of_the_contaminated_four_point_fit(lesson):
    """Chapter 3: MAD of the OLS residuals (-1.4, 0.7, 2.8, -2.1) gives sigma_hat = 2.076, delta =
    1.345 sigma_hat = 2.792."""
    r = Z4 - H4 @ lstsq(H4, Z4)
    s = il.mad_sigma(r)
    lesson.agrees(s, "2.076", "sigma_hat")
    lesson.agrees(1.345 * s, "2.792", "MAD-inflated delta")


def test_mad_sigma_rejects_bad_input():
    """An empty, 2-D or non-finite residual vector is a ValueError."""
    for bad in ([], [[1.0, 2.0]], [1.0, np.nan]):
        with pytest.raises(ValueError):
            il.mad_sigma(bad)


def test_masking_in_two_numbers(lesson):
    """Chapter 5, worked example 7: r = (0.10, -0.20, 0.15, -0.05, 3.00); the outlier's Huber
    weight is
    0.0997 with delta = 1.345 x MAD scale, but 0.605 when the scale is the sample standard
    deviation."""
    r = np.array([0.10, -0.20, 0.15, -0.05, 3.00])
    robust = il.huber_weight(r, 1.345 * il.mad_sigma(r))
    lesson.agrees(robust[-1], "0.0997", "outlier weight, MAD scale")
    assert robust[:4] == pytest.approx(np.ones(4))
    masked = il.huber_weight(r, 1.345 * np.std(r, ddof=1))
    lesson.agrees(masked[-1], "0.605", "outlier weight, sample-std scale")


# --------------------------------------------------------------------------
# the weighted solve
# --------------------------------------------------------------------------

def test_weighted_lstsq_against_numpy_lstsq():
    """Random weighted problems: the QR route equals numpy.linalg.lstsq on sqrt(w)-scaled rows."""
    rng = np.random.default_rng(5)
    for N, p in ((6, 2), (40, 3), (200, 5)):
        H, z, w = rng.normal(size=(N, p)), rng.normal(size=N), rng.uniform(0.01, 2.0, N)
        s = np.sqrt(w)
        assert il.weighted_lstsq(H, z, w) == pytest.approx(lstsq(H * s[:, None], z * s), abs=1e-10)


def test_zero_weights_remove_rows():
    """A zero weight is the same as deleting the row."""
    rng = np.random.default_rng(6)
    H, z = rng.normal(size=(10, 2)), rng.normal(size=10)
    w = np.ones(10)
    w[[2, 7]] = 0.0
    keep = w > 0
    assert il.weighted_lstsq(H, z, w) == pytest.approx(lstsq(H[keep], z[keep]), abs=1e-12)


def test_chapter_2_down_weighted_line(lesson):
    """Chapter 2: (0,1), (1,3), (2,4), w = (1, 1, 0.01) -> (1.0095, 1.9714); exactly (1.06, 2.07) /
    1.05."""
    theta = il.weighted_lstsq([[1, 0], [1, 1], [1, 2]], [1, 3, 4], [1, 1, 0.01])
    for value, printed in zip(theta, ("1.0095", "1.9714"), strict=True):
        lesson.agrees(value, printed, "down-weighted line")
    assert theta == pytest.approx([1.06 / 1.05, 2.07 / 1.05], abs=1e-12)


def test_weighted_lstsq_errors():
    """Mismatched shapes and negative weights are ValueErrors; too little weight is a
    LinAlgError."""
    H = np.ones((3, 2))
    H[:, 1] = [0, 1, 2]
    with pytest.raises(ValueError, match=r"\(3,\)"):
        il.weighted_lstsq(H, [1.0, 2.0, 3.0], [1.0, 1.0])
    with pytest.raises(ValueError):
        il.weighted_lstsq(H, [1.0, 2.0, 3.0], [1.0, -1.0, 1.0])
    with pytest.raises(np.linalg.LinAlgError):
        il.weighted_lstsq(H, [1.0, 2.0, 3.0], [0.0, 0.0, 1.0])      # one row left for two unknowns


# --------------------------------------------------------------------------
# IRLS on Chapter 3's four points
# --------------------------------------------------------------------------

def test_four_point_ols_slope_flip(lesson):
    """Chapter 3, worked example 1: one outlier in four points flips the slope: OLS (2.400,
    -0.100)."""
    theta = il.weighted_lstsq(H4, Z4, np.ones(4))
    assert theta == pytest.approx(lstsq(H4, Z4), abs=1e-13)
    lesson.agrees(theta[0], "2.400", "OLS intercept")
    lesson.agrees(theta[1], "\u22120.100", "OLS slope")


def test_huber_first_reweight_from_ols(lesson):
    """Chapter 3, worked example 3: w = (1/1.4, 1, 1/2.8, 1/2.1), first reweight (2.2517, -0.0753).

    Erratum: exactly, the intercept is 2.251765 (exact rationals below), which
    rounds to 2.2518.  The lesson carried four-decimal intermediates (det
    7.2277, 16.2754) through the hand solve; the slope -0.0753 is right.
    """
    a, b = solve2_exact([Fraction(5, 7), 1, Fraction(5, 14), Fraction(10, 21)], X4, Z4)
    fit = il.irls(H4, Z4, "huber", 1.0, scale=1.0)
    assert fit.theta_trace[0] == pytest.approx([float(a), float(b)], abs=1e-12)
    w0 = Fraction(5, 7) + 1 + Fraction(5, 14) + Fraction(10, 21)
    assert fit.sum_w_trace[0] == pytest.approx(float(w0))
    lesson.erratum(fit.theta_trace[0][0], "2.2517", "first Huber reweight, intercept")
    lesson.agrees(fit.theta_trace[0][0], "2.2518", "first Huber reweight, intercept (correct)")
    lesson.agrees(fit.theta_trace[0][1], "\u22120.0753", "first Huber reweight, slope")


def test_huber_five_more_sweeps(lesson):
    """Chapter 3: "five more iterations bring it to (2.067, -0.050)" -- the sixth sweep, checked
    against the same six sweeps done in exact rational arithmetic."""
    a, b = Fraction(12, 5), Fraction(-1, 10)
    for _ in range(6):
        r = [zi - a - b * xi for xi, zi in zip(X4, Z4, strict=True)]
        w = [min(Fraction(1), 1 / abs(ri)) if ri != 0 else Fraction(1) for ri in r]
        a, b = solve2_exact(w, X4, Z4)
    fit = il.irls(H4, Z4, "huber", 1.0, scale=1.0)
    assert fit.theta_trace[5] == pytest.approx([float(a), float(b)], abs=1e-11)
    lesson.agrees(fit.theta_trace[5][0], "2.067", "Huber after six sweeps, intercept")
    lesson.agrees(fit.theta_trace[5][1], "\u22120.050", "Huber after six sweeps, slope")


def test_huber_cannot_recover_from_any_start():
    """Chapter 3 says Huber from an OLS start stalls because of the start.  Checked: it is the
    kernel.

    With delta = 1 the Huber cost of this problem is minimised (J = 5) on a
    whole set of lines, every one with slope <= 0; the true line (1, 2) costs
    6.5.  So IRLS converges to J = 5 from the OLS start *and* from the
    consensus start, and SciPy's Huber fit lands elsewhere on the same flat
    minimum -- the answer to "does the start matter?" is no for a convex
    kernel; bounded influence plus leverage is what fails here.
    """
    oracle = scipy_fit(H4, Z4, "huber", 1.0, [0.0, 0.0])
    J_min = il.robust_cost(H4, Z4, oracle.x, "huber", 1.0)
    assert J_min == pytest.approx(oracle.cost, rel=1e-12) and J_min == pytest.approx(5.0, abs=1e-9)
    assert il.robust_cost(H4, Z4, [1.0, 2.0], "huber", 1.0) == pytest.approx(6.5)
    for start in (None, il.lmeds_line(X4, Z4)):
        fit = il.irls(H4, Z4, "huber", 1.0, theta0=start, scale=1.0, iters=20_000)
        assert il.robust_cost(H4, Z4, fit.theta, "huber", 1.0) == pytest.approx(J_min, abs=1e-8)
        assert fit.theta[1] < 1e-6, (
            f"from {start}: slope {fit.theta[1]} -- Huber's minimum is a wrong line")


def test_mad_delta_fit_is_least_squares_again(lesson):
    """Chapter 3: Huber with delta = 1.345 x MAD (re-estimated every sweep) from OLS ends at
    (2.398, -0.102) with every weight >= 0.994 -- the kernel never engaged."""
    fit = il.irls(H4, Z4, "huber", 1.345)
    assert fit.converged
    # oracle: at a fixed point, theta is the weighted LS fit with the weights its own MAD implies
    r = Z4 - H4 @ fit.theta
    w_star = il.huber_weight(r, 1.345 * median_abs_deviation(r, scale="normal"))
    s = np.sqrt(w_star)
    assert fit.theta == pytest.approx(lstsq(H4 * s[:, None], Z4 * s), abs=1e-9)
    lesson.agrees(fit.theta[0], "2.398", "MAD-delta intercept")
    lesson.agrees(fit.theta[1], "\u22120.102", "MAD-delta slope")
    assert fit.w.min() >= 0.994 and fit.w == pytest.approx(w_star, abs=1e-9)


def test_cauchy_from_the_consensus_start(lesson):
    """Chapter 3, worked example 4: from (1, 2), c = 1: (1.0892, 1.8662), then (1.0986, 1.8511),
    settling near (1.100, 1.848); the converged fit equals SciPy's loss='cauchy' fit."""
    start = il.lmeds_line(X4, Z4)
    fit = il.irls(H4, Z4, "cauchy", 1.0, theta0=start, scale=1.0)
    a, b = solve2_exact([1, 1, 1, Fraction(1, 50)], X4, Z4)
    assert fit.theta_trace[0] == pytest.approx([float(a), float(b)], abs=1e-12)
    for row, printed in ((0, ("1.0892", "1.8662")), (1, ("1.0986", "1.8511"))):
        for v, p in zip(fit.theta_trace[row], printed, strict=True):
            lesson.agrees(v, p, f"Cauchy sweep {row + 1}")
    lesson.agrees(fit.theta[0], "1.100", "Cauchy converged intercept")
    lesson.agrees(fit.theta[1], "1.848", "Cauchy converged slope")
    assert fit.theta == pytest.approx(scipy_fit(H4, Z4, "cauchy", 1.0, start).x, abs=1e-8)
    assert fit.converged and fit.sweeps == len(fit.theta_trace)


def test_irls_result_is_a_frozen_record_of_plain_data():
    """irls returns an IRLSResult: frozen, its fields plain arrays, a float, an int and a bool, so
    the grader's channel can send it as a dict of its fields."""
    fit = il.irls(H4, Z4, "cauchy", 1.0, theta0=[1.0, 2.0], scale=1.0, iters=5)
    assert type(fit) is il.IRLSResult and dataclasses.is_dataclass(fit)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.theta = None
    assert [f.name for f in dataclasses.fields(fit)] == [
        "theta", "w", "scale", "sweeps", "converged", "theta_trace", "sum_w_trace"]
    assert fit.theta.shape == (2,) and fit.theta.dtype == np.float64 and fit.w.shape == (4,)
    assert type(fit.sweeps) is int and fit.sweeps == 5 and type(fit.converged) is bool
    assert type(fit.scale) is float and fit.scale == 1.0
    assert fit.theta_trace.shape == (5, 2) and fit.sum_w_trace.shape == (5,)
    assert np.array_equal(fit.theta_trace[-1], fit.theta)


def test_irls_reports_the_scale_of_the_final_residuals():
    """With scale="mad" the reported scale is the MAD of the residuals at the final estimate
    (scipy's
    median_abs_deviation), and the final weights are the kernel's at those whitened residuals."""
    fit = il.irls(HB, ZB, "huber", 1.345, iters=200)
    r = ZB - HB @ fit.theta
    assert fit.scale == pytest.approx(median_abs_deviation(r, scale="normal"), rel=1e-13)
    assert fit.w == pytest.approx(np.minimum(1.0, 1.345 * fit.scale / np.abs(r)), rel=1e-13)


def test_irls_accepts_a_weight_function():
    """A callable kernel (here Huber's weight) gives the same fit as the kernel's name."""
    by_name = il.irls(HB, ZB, "huber", 1.0, scale=1.0).theta
    by_func = il.irls(HB, ZB, il.huber_weight, 1.0, scale=1.0).theta
    assert by_func == pytest.approx(by_name, abs=0)


def test_irls_input_errors():
    """Bad inputs are ValueErrors that say what is wrong; a zero MAD scale is refused, not
    floored."""
    with pytest.raises(ValueError, match="kernel"):
        il.irls(H4, Z4, "tukey", 1.0)
    with pytest.raises(ValueError, match=r"\(2,\)"):
        il.irls(H4, Z4, "huber", 1.0, theta0=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="scale"):
        il.irls(H4, Z4, "huber", 1.0, scale="std")
    with pytest.raises(ValueError, match="iters"):
        il.irls(H4, Z4, "huber", 1.0, iters=0)
    with pytest.raises(ValueError, match="MAD"):
        il.irls(H4, Z4, "cauchy", 1.0, theta0=[1.0, 2.0])  # residuals (0, 0, 0, -7): MAD = 0


# --------------------------------------------------------------------------
# the batched IRLS
# --------------------------------------------------------------------------

def _contaminated_lines(seed, B, N=30, rate=0.2):
    """B data sets on one design: lines with 20 % gross outliers."""
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 10.0, N))
    Z = (rng.uniform(-2, 2, (B, 1)) + rng.uniform(0.5, 3.0, (B, 1)) * x
         + 0.3 * rng.standard_normal((B, N)))
    bad = rng.random((B, N)) < rate
    Z[bad] += rng.choice([-1.0, 1.0], bad.sum()) * rng.uniform(5, 15, bad.sum())
    return il.line_design(x), Z


def _quadratic_design(seed, B, N=25):
    rng = np.random.default_rng(seed)
    t = np.linspace(-1.0, 1.0, N)
    H = np.column_stack([np.ones(N), t, t * t])
    Z = rng.standard_normal((B, 3)) @ H.T + 0.1 * rng.standard_cauchy((B, N))
    return H, Z


BATCH_CASES = {   # id -> (data, kernel, tune, start, scale, iters, tol)
    "huber-mad-ols": (lambda: _contaminated_lines(1, 40), "huber", 1.345, None, "mad", 50, 1e-10),
    "cauchy-mad-shared-start": (lambda: _contaminated_lines(2, 40), "cauchy", 2.3849, "shared",
                                "mad", 200, 1e-11),
    "cauchy-fixed-own-starts": (lambda: _contaminated_lines(3, 40), "cauchy", 1.0, "own", 0.7,
                                500, 1e-12),
    "huber-fixed-capped": (lambda: _contaminated_lines(4, 40), "huber", 1.0, None, 1.0, 15, 1e-8),
    "l2-fixed": (lambda: _contaminated_lines(5, 10), "l2", 1.0, None, 1.0, 5, 1e-10),
    "quadratic-cauchy-record": (lambda: _quadratic_design(6, 30), il.CAUCHY, 2.3849, None, "mad",
                                300, 1e-10),
    "bench-huber-clean-draws": (lambda: (HB, 1 + 2 * XB + 0.35 * np.random.default_rng(7)
                                         .standard_normal((60, 14))), "huber", 0.2, None, 1.0,
                                10_000, 1e-12),
}


@pytest.mark.parametrize("case", sorted(BATCH_CASES))
def test_irls_batch_equals_irls_fit_for_fit(case):
    """Every row of irls_batch is irls on that row: theta and w to 1e-12, the same scale, sweep
    count
    and verdict -- on kernels by name and by record, MAD and fixed scales, no start, one shared
    start and one start per row, with rows that stop at different sweeps (and, capped, some that
    never converge)."""
    make, kernel, tune, start, scale, iters, tol = BATCH_CASES[case]
    H, Z = make()
    B, p = Z.shape[0], H.shape[1]
    starts = {None: None, "shared": np.array([0.5, 1.5]),
              "own": np.random.default_rng(8).normal(size=(B, p))}[start]
    out = il.irls_batch(H, Z, kernel, tune, theta0=starts, scale=scale, iters=iters, tol=tol)
    assert out.theta.shape == (B, p) and out.w.shape == Z.shape and out.scale.shape == (B,)
    assert out.sweeps.dtype == np.int64 and out.converged.dtype == bool
    for b in range(B):
        t0 = starts if starts is None or starts.ndim == 1 else starts[b]
        one = il.irls(H, Z[b], kernel, tune, theta0=t0, scale=scale, iters=iters, tol=tol)
        assert out.theta[b] == pytest.approx(one.theta, abs=1e-12, rel=1e-12), b
        assert out.w[b] == pytest.approx(one.w, abs=1e-12, rel=1e-12), b
        assert out.scale[b] == pytest.approx(one.scale, rel=1e-12), b
        assert (out.sweeps[b], out.converged[b]) == (one.sweeps, one.converged), b
    if kernel != "l2":
        assert np.unique(out.sweeps).size > 2, "rows should stop at different sweeps"
    if case == "huber-fixed-capped":
        assert not out.converged.all() and out.converged.any()
        assert np.all(out.sweeps[~out.converged] == iters)


def test_batched_solve_matches_lstsq_and_keeps_qr_digits():
    """The batched weighted solve against numpy.linalg.lstsq on sqrt(w)-scaled rows, including a
    design of condition number 1e8, where the normal equations would lose every digit."""
    from irls_lab.fit import _weighted_solve_batch

    rng = np.random.default_rng(12)
    U, _ = np.linalg.qr(rng.standard_normal((30, 3)))
    V, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    for H, rel in ((rng.normal(size=(30, 3)), 1e-12), ((U * np.geomspace(1, 1e-8, 3)) @ V.T, 1e-6)):
        theta = rng.standard_normal((20, 3))
        Z = theta @ H.T + 1e-3 * rng.standard_normal((20, 30))
        W = rng.uniform(0.1, 2.0, (20, 30))
        got = _weighted_solve_batch(H, Z, W)
        for b in range(20):
            s = np.sqrt(W[b])
            exp = lstsq(H * s[:, None], Z[b] * s)
            assert np.linalg.norm(got[b] - exp) <= rel * np.linalg.norm(exp), b


def test_irls_batch_input_errors():
    """Shapes are checked and a zero MAD, a rank-deficient row or a bad start is refused, naming
    it."""
    H, Z = _contaminated_lines(9, 4)
    with pytest.raises(ValueError, match="Z must have shape"):
        il.irls_batch(H, Z[:, :-1], "huber", 1.0)
    with pytest.raises(ValueError, match="theta0"):
        il.irls_batch(H, Z, "huber", 1.0, theta0=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="kernel"):
        il.irls_batch(H, Z, "tukey", 1.0)
    flat = np.vstack([Z, H @ [1.0, 2.0]])
    with pytest.raises(ValueError, match="data set 4"):
        il.irls_batch(H, flat, "huber", 1.0, theta0=[1.0, 2.0])
    with pytest.raises(np.linalg.LinAlgError):
        il.irls_batch(np.ones((30, 2)), Z, "huber", 1.0)


# --------------------------------------------------------------------------
# consensus
# --------------------------------------------------------------------------

def test_lmeds_against_a_brute_force_loop():
    """LMedS equals a plain double loop over pairs scoring the (N//2 + 1)-th smallest squared
    residual."""
    rng = np.random.default_rng(3)
    for x, z in ((XB, ZB), (X4, Z4), (rng.uniform(0, 5, 23), rng.normal(size=23))):
        h = len(x) // 2 + 1
        best = None
        for i in range(len(x)):
            for j in range(i + 1, len(x)):
                if x[i] == x[j]:
                    continue
                b = (z[j] - z[i]) / (x[j] - x[i])
                a = z[i] - b * x[i]
                score = sorted((z - a - b * x) ** 2)[h - 1]
                if best is None or score < best[0]:
                    best = (score, a, b)
        assert il.lmeds_line(x, z) == pytest.approx(best[1:], abs=1e-12)


def test_lmeds_is_deterministic_and_refuses_vertical_data():
    """Same data, same start; every x equal has no line to offer."""
    assert np.array_equal(il.lmeds_line(XB, ZB), il.lmeds_line(XB.copy(), ZB.copy()))
    with pytest.raises(ValueError):
        il.lmeds_line([1.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError):
        il.two_point_line([1.0, 1.0], [0.0, 1.0], 0, 1)


# --------------------------------------------------------------------------
# the fitting bench (Chapter 4)
# --------------------------------------------------------------------------

def test_clean_bench_is_the_preset_with_the_pull_undone(lesson):
    """Chapter 4: the clean bench is the same fourteen points with point 6 not pulled down by 13.0
    ("9.976 (untouched)"); its largest OLS residual is 0.839, and its OLS residual standard error
    is the 0.434 the lesson calls sigma_hat."""
    xc, zc = il.bench_points(clean=True)
    assert np.array_equal(xc, XB)
    assert zc[INLIERS] == pytest.approx(ZB[INLIERS], abs=0) and zc[K] - ZB[K] == pytest.approx(13.0)
    lesson.agrees(zc[K], "9.976", "untouched y of point 6")
    r = zc - HB @ lstsq(HB, zc)
    lesson.agrees(np.abs(r).max(), "0.839", "largest clean residual")
    lesson.agrees(np.sqrt(r @ r / 12), "0.434", "clean OLS residual standard error")


def test_bench_huber_irls(lesson):
    """Chapter 4: Huber IRLS (delta = 1) on the frozen points: (1.064177, 1.989727), stopping at
    zero-based sweep 7 (8 solves) -- and SciPy's loss='huber', f_scale=1 fit agrees."""
    fit = il.irls(HB, ZB, "huber", 1.0, scale=1.0, iters=40, tol=1e-12)
    for v, p in zip(fit.theta, ("1.064177", "1.989727"), strict=True):
        lesson.agrees(v, p, "bench Huber fit")
    assert fit.theta == pytest.approx(scipy_fit(HB, ZB, "huber", 1.0, [0.0, 0.0]).x, abs=1e-7)
    assert fit.sweeps == 8 and fit.converged
    lesson.agrees(fit.w.sum(), "13.0753", "sum of final weights")
    lesson.agrees(fit.w[K], "0.0753", "outlier's final weight")


def test_bench_sweep_trace(lesson):
    """Chapter 4's sweep table: OLS start (0.012309, 2.024788); sweep 0 (0.918721, 2.004124) with
    sum w = 11.8278; sweep 1 (1.052771, 1.991280), 13.0308; sweep 2 (1.064147, 1.989728),
    13.0754."""
    ols = lstsq(HB, ZB)
    for v, p in zip(ols, ("0.012309", "2.024788"), strict=True):
        lesson.agrees(v, p, "OLS start")
    fit = il.irls(HB, ZB, "huber", 1.0, scale=1.0, iters=40, tol=1e-12)
    rows = {0: ("0.918721", "2.004124", "11.8278"), 1: ("1.052771", "1.991280", "13.0308"),
            2: ("1.064147", "1.989728", "13.0754")}
    for k, (pa, pb, pw) in rows.items():
        lesson.agrees(fit.theta_trace[k][0], pa, f"sweep {k} intercept")
        lesson.agrees(fit.theta_trace[k][1], pb, f"sweep {k} slope")
        lesson.agrees(fit.sum_w_trace[k], pw, f"sweep {k} sum of weights")
    # sweep 0 is one weighted solve at the OLS residuals, done here by numpy
    w0 = np.minimum(1.0, 1.0 / np.abs(ZB - HB @ ols))
    s0 = np.sqrt(w0)
    assert fit.theta_trace[0] == pytest.approx(lstsq(HB * s0[:, None], ZB * s0), abs=1e-12)
    assert int(np.sum(w0 < 1)) == 6, "masking: five good points and the outlier below weight 1"


def test_bench_huber_fit_printed_elsewhere_in_chapter_4(lesson):
    """Erratum: Chapter 4 also prints the converged Huber fit as a = 1.06419040, b = 1.98972574 and
    as y = 1.064190 + 1.989726x.  The frozen points give (1.064177, 1.989727) -- the lesson's own
    code block prints that -- so the other two come from different (unrounded) data."""
    theta = scipy_fit(HB, ZB, "huber", 1.0, [0.0, 0.0]).x
    lesson.erratum(theta[0], "1.064190", "Huber intercept as printed in the displacement check")
    lesson.erratum(theta[0], "1.06419040", "Huber intercept to eight decimals")


def test_bench_scipy_cauchy(lesson):
    """Chapter 4: SciPy least_squares(loss='cauchy', f_scale=1) gives (1.064873, 1.999739); IRLS
    from
    the Huber fit converges to the same point."""
    oracle = scipy_fit(HB, ZB, "cauchy", 1.0, [0.0, 0.0]).x
    for v, p in zip(oracle, ("1.064873", "1.999739"), strict=True):
        lesson.agrees(v, p, "SciPy Cauchy fit")
    huber = il.irls(HB, ZB, "huber", 1.0, scale=1.0).theta
    theta = il.irls(HB, ZB, "cauchy", 1.0, theta0=huber, scale=1.0, tol=1e-13, iters=500).theta
    assert theta == pytest.approx(oracle, abs=1e-8)


def test_bench_inliers_only_fit(lesson):
    """Erratum: Chapter 4 prints the thirteen-inlier fit as y = 1.156607 + 1.986645x.

    numpy.linalg.lstsq on the frozen points gives (1.156593, 1.986647).  Even
    with the unrounded x = 10 i / 13 the intercept is 1.156597, so the
    lesson's pair was computed on data other than the frozen points.
    """
    inl = lstsq(HB[INLIERS], ZB[INLIERS])
    assert il.weighted_lstsq(HB, ZB, INLIERS.astype(float)) == pytest.approx(inl, abs=1e-12)
    lesson.erratum(inl[0], "1.156607", "inlier-only intercept")
    lesson.erratum(inl[1], "1.986645", "inlier-only slope")
    lesson.agrees(inl[0], "1.156593", "inlier-only intercept (correct)")
    lesson.agrees(inl[1], "1.986647", "inlier-only slope (correct)")


def test_bench_shares(lesson):
    """Chapter 4: outlier shares at the Huber fit, intercept 0.18756 and slope 0.18483 (ratio
    0.9854 =
    x_k / xbar_psi); under L2 exactly 1/2 on both arms (sum |x r| = 114.294 = 2 x 57.147);
    Cauchy at its fit 2.14 % with sum |psi| = 3.487.

    Erratum in the last digit: the hand check adds rounded pieces
    (13 x 0.26251 + 0.0747) to get 3.4873; the sum is 3.487364, i.e. 3.4874.
    """
    huber = scipy_fit(HB, ZB, "huber", 1.0, [0.0, 0.0]).x
    s = il.shares(HB, ZB, huber, "huber", 1.0)
    assert s.shape == (14, 2) and s.sum(axis=0) == pytest.approx([1.0, 1.0], abs=1e-14)
    lesson.agrees(s[K, 0], "0.18756", "Huber intercept share")
    lesson.agrees(s[K, 1], "0.18483", "Huber slope share")
    psi = np.clip(ZB - HB @ huber, -1, 1)                       # by hand: Huber psi is a clip
    xbar = np.sum(np.abs(XB * psi)) / np.sum(np.abs(psi))
    assert s[K, 1] / s[K, 0] == pytest.approx(XB[K] / xbar, rel=1e-12)
    lesson.agrees(s[K, 1] / s[K, 0], "0.9854", "leverage ratio")
    ols = lstsq(HB, ZB)
    assert il.shares(HB, ZB, ols, "l2")[K] == pytest.approx([0.5, 0.5], abs=1e-12)
    r = ZB - HB @ ols
    lesson.agrees(np.sum(np.abs(XB * r)), "114.294", "sum |x r| under L2")
    lesson.agrees(abs(XB[K] * r[K]), "57.147", "outlier's |x r| under L2")
    cauchy = scipy_fit(HB, ZB, "cauchy", 1.0, [0.0, 0.0]).x
    rc = ZB - HB @ cauchy
    sum_psi = np.sum(np.abs(rc / (1 + rc ** 2)))
    lesson.agrees(sum_psi, "3.487", "sum |psi| under Cauchy (the table)")
    lesson.erratum(sum_psi, "3.4873", "sum |psi| under Cauchy (the hand check)")
    lesson.agrees(100 * il.shares(HB, ZB, cauchy, "cauchy", 1.0)[K, 0], "2.14", "Cauchy share, %")


def test_bench_frozen_offset(lesson):
    """Chapter 4: the Huber fit minus the inlier-only fit is delta G^-1 [1, x_k] with sign(r_k).

    The identity holds exactly (oracle: SciPy's Huber fit minus numpy's
    inlier fit).  Erratum in the last digit: the lesson prints
    (-0.092417, 0.003081); the frozen points give (-0.0924165, 0.0030805),
    i.e. (-0.092416, 0.003080).  The lesson's digits are reproduced with the
    unrounded x = 10 i / 13 (checked below), as are its inlier sums
    s22 = 463.3136 and det 1747.929 (frozen points: 463.3133, 1747.927).
    """
    dtheta, holds = il.frozen_offset(HB, ZB, K, 1.0)
    oracle = scipy_fit(HB, ZB, "huber", 1.0, [0.0, 0.0]).x - lstsq(HB[INLIERS], ZB[INLIERS])
    assert holds and dtheta == pytest.approx(oracle, abs=1e-7)     # SciPy's robust fit: ~1e-8
    lesson.erratum(dtheta[0], "\u22120.092417", "frozen offset, intercept")
    lesson.erratum(dtheta[1], "0.003081", "frozen offset, slope")
    G = HB[INLIERS].T @ HB[INLIERS]
    lesson.agrees(G[0, 1], "65.3846", "inlier sum of x")
    lesson.erratum(G[1, 1], "463.3136", "inlier sum of x^2")
    lesson.erratum(np.linalg.det(G), "1747.929", "inlier determinant")
    x_exact = np.arange(14) * 10 / 13
    H_exact = il.line_design(x_exact)
    d_exact, _ = il.frozen_offset(H_exact, ZB, K, 1.0)
    lesson.agrees(d_exact[0], "\u22120.092417", "frozen offset with x = 10 i / 13")
    lesson.agrees(d_exact[1], "0.003081", "frozen offset with x = 10 i / 13")


def test_frozen_offset_is_linear_in_delta_only_while_the_inliers_stay_inside(lesson):
    """Chapter 4: "halve delta to 0.5 ... -0.046209, exactly half; double it to 2 ... -0.184834".

    The formula is linear in delta, but it is where the Huber fit lands only
    while every inlier sits inside delta.  At delta = 2 it does (the fit moves
    exactly twice as far: -0.184833 on the frozen points, the lesson's
    -0.184834 again being the unrounded-x value).  At delta = 0.5 the
    inliers' residuals reach 0.86, so Huber clips good points too and the fit
    really moves by (-0.1716, +0.0199), not (-0.0462, +0.0015): the lesson's
    implied claim is wrong there, and ``holds`` says so.
    """
    inl = lstsq(HB[INLIERS], ZB[INLIERS])
    d2, holds2 = il.frozen_offset(HB, ZB, K, 2.0)
    moved2 = scipy_fit(HB, ZB, "huber", 2.0, [0.0, 0.0]).x - inl
    assert holds2 and d2 == pytest.approx(moved2, abs=1e-7)
    assert d2 == pytest.approx(2 * il.frozen_offset(HB, ZB, K, 1.0)[0], rel=1e-13)
    lesson.erratum(d2[0], "\u22120.184834", "offset at delta = 2")
    d05, holds05 = il.frozen_offset(HB, ZB, K, 0.5)
    moved05 = scipy_fit(HB, ZB, "huber", 0.5, [0.0, 0.0]).x - inl
    assert not holds05 and moved05[0] == pytest.approx(-0.1716, abs=1e-4)
    assert d05[0] == pytest.approx(-0.0462082, abs=1e-7)
    lesson.erratum(d05[0], "\u22120.046209", "offset at delta = 0.5, formula")


# --------------------------------------------------------------------------
# basins
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def starts():
    huber = il.irls(HB, ZB, "huber", 1.0, scale=1.0, tol=1e-13, iters=100).theta
    return huber, il.two_point_line(XB, ZB, K, K + 1)


BASIN_TABLE = {   # Chapter 4 (costs first): c -> J_a, J_b, sensible fit, cold-start fit
    0.2: ("0.4794", "2.5997", ("0.970", "2.008"), ("\u221288.706", "18.573")),
    0.3: ("0.8041", "5.4067", ("0.970", "2.013"), ("\u221287.958", "18.423")),
    0.5: ("1.4961", "10.2464", ("0.992", "2.011"), ("\u221238.345", "7.727")),
    0.6: ("1.8649", "1.8649", ("1.008", "2.009"), ("1.008", "2.009")),
    1.0: ("3.5076", "3.5076", ("1.065", "2.000"), ("1.065", "2.000")),
}


@pytest.mark.parametrize("c", sorted(BASIN_TABLE))
def test_basin_table(lesson, starts, c):
    """Chapter 4's two-start table: both fits and both costs at each c; each fit is a genuine local
    minimum (SciPy's Cauchy fit started there stays put)."""
    out = il.basin_gap(HB, ZB, c, *starts)
    (Ja, Jb, pa, pb) = BASIN_TABLE[c]
    assert out.converged
    for key, pt, pJ, Jkey in (("theta_a", pa, Ja, "J_a"), ("theta_b", pb, Jb, "J_b")):
        for v, p in zip(getattr(out, key), pt, strict=True):
            lesson.agrees(v, p, f"c = {c}, {key}")
        lesson.agrees(getattr(out, Jkey), pJ, f"c = {c}, {Jkey}")
        oracle = scipy_fit(HB, ZB, "cauchy", c, getattr(out, key))
        assert oracle.x == pytest.approx(getattr(out, key), abs=1e-6)
        assert getattr(out, Jkey) == pytest.approx(oracle.cost, rel=1e-10)
    assert out.gap == pytest.approx(abs(out.J_a - out.J_b) / min(out.J_a, out.J_b))


def test_basin_table_c_04(lesson, starts):
    """Erratum: at c = 0.4 the lesson prints the cold-start fit as (-86.610, 18.151) with cost
    9.0464.  The converged fit, confirmed a local minimum by SciPy, is (-86.6138, 18.1521) with
    cost 9.046508: (-86.614, 18.152) and 9.0465.  The sensible start's row agrees."""
    out = il.basin_gap(HB, ZB, 0.4, *starts)
    lesson.agrees(out.J_a, "1.1428", "c = 0.4, sensible cost")
    for v, p in zip(out.theta_a, ("0.978", "2.013"), strict=True):
        lesson.agrees(v, p, "c = 0.4, sensible fit")
    assert scipy_fit(HB, ZB, "cauchy", 0.4, out.theta_b).x == pytest.approx(out.theta_b, abs=1e-6)
    lesson.erratum(out.theta_b[0], "\u221286.610", "c = 0.4, cold intercept")
    lesson.erratum(out.theta_b[1], "18.151", "c = 0.4, cold slope")
    assert out.J_b == pytest.approx(scipy_fit(HB, ZB, "cauchy", 0.4, out.theta_b).cost, rel=1e-10)
    lesson.erratum(out.J_b, "9.0464", "c = 0.4, cold cost")
    lesson.agrees(out.J_b, "9.0465", "c = 0.4, cold cost (correct)")


def test_a_third_basin(lesson):
    """Chapter 4: from the line through the outlier and its left neighbour (slope -15.65), c = 0.2
    reaches a third minimum with J = 2.6389 and slope -15.551.

    Erratum in the last digit: the slope is -15.5519 (SciPy confirms the
    minimum), i.e. -15.552.  The lesson also quotes the +18.57 basin's cost
    as 2.5996 in this paragraph; its own table (and this code) say 2.5997.
    """
    left = il.two_point_line(XB, ZB, K - 1, K)
    lesson.agrees(left[1], "\u221215.65", "left-neighbour start slope")
    fit = il.irls(HB, ZB, "cauchy", 0.2, theta0=left, scale=1.0, iters=10_000, tol=1e-12)
    assert fit.converged
    assert fit.theta == pytest.approx(scipy_fit(HB, ZB, "cauchy", 0.2, fit.theta).x, abs=1e-6)
    lesson.agrees(il.robust_cost(HB, ZB, fit.theta, "cauchy", 0.2), "2.6389", "third basin cost")
    lesson.erratum(fit.theta[1], "\u221215.551", "third basin slope")
    right = il.irls(HB, ZB, "cauchy", 0.2, theta0=il.two_point_line(XB, ZB, K, K + 1), scale=1.0,
                    iters=10_000, tol=1e-12).theta
    lesson.erratum(il.robust_cost(HB, ZB, right, "cauchy", 0.2), "2.5996", "+18.57 basin cost")


def test_wrong_basin_adopts_the_outlier(lesson, starts):
    """Chapter 4: at c = 0.2 in the cold basin the outlier's Cauchy share is 41.4 %."""
    out = il.basin_gap(HB, ZB, 0.2, *starts)
    lesson.agrees(100 * il.shares(HB, ZB, out.theta_b, "cauchy", 0.2)[K, 0], "41.4", "wrong-basin "
                                                                                     "share")


def test_sensible_starts_agree(starts):
    """Chapter 4: OLS, Huber, zero and truth starts reach the same Cauchy cost (to ~1e-15 here)."""
    for c in (0.2, 0.3, 0.5, 0.7, 1.0, 1.5):
        Js = [il.robust_cost(HB, ZB, il.irls(HB, ZB, "cauchy", c, theta0=s, scale=1.0,
                                              iters=10_000, tol=1e-12).theta, "cauchy", c)
              for s in (lstsq(HB, ZB), starts[0], np.zeros(2), np.array([1.0, 2.0]))]
        assert (max(Js) - min(Js)) / min(Js) < 1e-12


def _cauchy_grad_hess(theta, c):
    r = ZB - HB @ theta
    u = (r / c) ** 2
    grad = -HB.T @ (r / (1 + u))
    hess = HB.T @ (((1 - u) / (1 + u) ** 2)[:, None] * HB)
    return grad, hess


def test_basin_boundary(lesson, starts):
    """Erratum: Chapter 4 bisects the basin boundary to c = 0.5364.  The converged value is 0.5282.

    Independent oracle: the second basin ends where its minimum merges with a
    saddle -- grad J = 0 and det(Hess J) = 0 together.  scipy.optimize.fsolve
    on those three equations (unknowns a, b, c), started near the c = 0.5
    cold fit, gives c* = 0.52832.  Below it the cold basin exists; above it
    it does not.  The lesson's number is an artefact of its 40-sweep cap:
    near c*, IRLS crawls past the ghost of the vanished minimum, a capped
    solve is still there and reports two basins; a 40-sweep bisection
    reproduces 0.5364 exactly (shown below, with this package's irls).
    """
    def equations(v):
        g, h = _cauchy_grad_hess(v[:2], v[2])
        return [g[0], g[1], np.linalg.det(h)]

    cold_05 = il.basin_gap(HB, ZB, 0.5, *starts).theta_b
    a, b, c_star = fsolve(equations, [cold_05[0], cold_05[1], 0.52], xtol=1e-13)
    assert np.max(np.abs(equations([a, b, c_star]))) < 1e-8 and 0.5 < c_star < 0.6
    found = il.basin_boundary(HB, ZB, *starts, lo=0.2, hi=1.5)
    assert abs(found - c_star) < 2e-4, f"bisection {found} vs saddle-node {c_star}"
    lesson.agrees(found, "0.528", "basin boundary (correct)")
    lesson.erratum(found, "0.5364", "basin boundary")
    lesson.erratum(c_star, "0.5364", "saddle-node width")

    def capped_gap(c):                                  # the lesson's procedure, 40 sweeps
        Ja, Jb = (il.robust_cost(HB, ZB, il.irls(HB, ZB, "cauchy", c, theta0=s, scale=1.0,
                                                  iters=40, tol=1e-12).theta, "cauchy", c)
                  for s in starts)
        return abs(Ja - Jb) / min(Ja, Jb)

    lo, hi = 0.2, 1.5
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if capped_gap(mid) > 1e-3 else (lo, mid)
    lesson.agrees(lo, "0.5364", "40-sweep-capped bisection")


def test_basin_fold(starts):
    """basin_fold is the saddle-node of the cost, not the edge of one start's reach.

    Oracles: fsolve on grad J = 0, det(Hess J) = 0 written out in this file
    (psi' as (1 - u) / (1 + u)^2); and SciPy's Cauchy fit, which 1e-5 below
    the fold still finds a genuine local minimum near the outlier line
    (positive-definite Hessian, far from the sensible fit), and 1e-5 above it
    slides to the sensible fit.  Between basin_boundary (0.52824) and the fold
    the minimum exists, but the outlier-line start no longer drains into it.
    """
    def equations(v):
        g, h = _cauchy_grad_hess(v[:2], v[2])
        return [g[0], g[1], np.linalg.det(h)]

    c_star, theta_star = il.basin_fold(HB, ZB, starts[1], 0.5)
    cold_05 = il.basin_gap(HB, ZB, 0.5, *starts).theta_b
    oracle = fsolve(equations, [cold_05[0], cold_05[1], 0.52], xtol=1e-13)
    assert c_star == pytest.approx(oracle[2], abs=1e-10)
    assert theta_star == pytest.approx(oracle[:2], abs=1e-7)
    below = scipy_fit(HB, ZB, "cauchy", c_star - 1e-5, theta_star).x
    assert np.all(np.linalg.eigvalsh(_cauchy_grad_hess(below, c_star - 1e-5)[1]) > 0)
    assert np.max(np.abs(below - scipy_fit(HB, ZB, "cauchy", c_star - 1e-5, [1.0, 2.0]).x)) > 10
    above = scipy_fit(HB, ZB, "cauchy", c_star + 1e-5, theta_star).x
    sensible = scipy_fit(HB, ZB, "cauchy", c_star + 1e-5, [1.0, 2.0]).x
    assert above == pytest.approx(sensible, abs=1e-6)
    found = il.basin_boundary(HB, ZB, *starts, lo=0.2, hi=1.5)
    assert c_star - 2e-4 < found < c_star
    middle = 0.5 * (found + c_star)
    assert il.basin_gap(HB, ZB, middle, *starts).gap < 1e-3               # the start misses it
    lone = scipy_fit(HB, ZB, "cauchy", middle, theta_star).x                  # ... but it is there
    assert np.all(np.linalg.eigvalsh(_cauchy_grad_hess(lone, middle)[1]) > 0) and lone[1] > 5


def test_basin_fold_needs_a_converged_seed():
    """A seed solve stopped by its cap is refused, not followed."""
    with pytest.raises(RuntimeError, match="did not converge"):
        il.basin_fold(HB, ZB, il.two_point_line(XB, ZB, K, K + 1), 0.5, iters=3)


def test_basin_boundary_rejects_a_bad_bracket(starts):
    """A bracket that does not straddle the boundary is a ValueError, not a silent answer."""
    with pytest.raises(ValueError):
        il.basin_boundary(HB, ZB, *starts, lo=0.7, hi=1.5)


# --------------------------------------------------------------------------
# the weight monitor
# --------------------------------------------------------------------------

MEAN_WEIGHT_TABLE = {1.0: ("1.00000", 0), 0.583: ("0.97351", 1), 0.471: ("0.94723", 3),
                     0.35: ("0.88695", 5), 0.2: ("0.67709", 9)}


@pytest.mark.parametrize("delta", sorted(MEAN_WEIGHT_TABLE))
def test_clean_bench_mean_weight(lesson, delta):
    """Chapter 4, Experiment 5: mean final Huber weight on the clean bench and points below w = 1.

    The counts agree (0, 1, 3, 5, 9).  Erratum in the fifth decimal for
    delta < 1: the frozen points give 0.97345, 0.94718, 0.88688, 0.67693
    against the printed 0.97351, 0.94723, 0.88695, 0.67709 (checked here on
    SciPy's Huber fit, so not an IRLS artefact); with unrounded x they do not
    reproduce either, so the lesson's table was made on other data.
    """
    xc, zc = il.bench_points(clean=True)
    Hc = il.line_design(xc)
    fit = il.irls(Hc, zc, "huber", delta, scale=1.0, iters=500, tol=1e-13)
    oracle = scipy_fit(Hc, zc, "huber", delta, [0.0, 0.0]).x
    assert fit.converged and fit.theta == pytest.approx(oracle, abs=1e-7)
    w_oracle = np.minimum(1.0, delta / np.abs(zc - Hc @ oracle))
    assert il.weight_health(fit.w, 0.0).mean_weight == pytest.approx(w_oracle.mean(), abs=1e-7)
    printed, below = MEAN_WEIGHT_TABLE[delta]
    assert int(np.sum(fit.w < 1)) == below
    if delta == 1.0:
        lesson.agrees(fit.w.mean(), printed, "mean weight, delta = 1")
    else:
        lesson.erratum(fit.w.mean(), printed, f"mean weight, delta = {delta}")


def test_weight_health_numbers():
    """weight_health against hand formulas: Kish effective sample size and the down-weighted
    fraction."""
    w = np.array([1.0, 1.0, 0.9, 0.4, 0.1, 0.0])
    h = il.weight_health(w, expected_outlier_rate=0.3)
    assert h.mean_weight == pytest.approx(3.4 / 6)
    assert h.n_eff_frac == pytest.approx(3.4 ** 2 / 2.98 / 6)
    assert h.frac_downweighted == pytest.approx(0.5) and h.looks_right is False
    assert il.weight_health(w, expected_outlier_rate=0.45).looks_right is True
    with pytest.raises(ValueError):
        il.weight_health(np.zeros(3), 0.1)
    with pytest.raises(ValueError):
        il.weight_health([1.2, 0.5], 0.1)


def test_weight_monitor_against_naive_windows():
    """Windowed means equal a direct mean over each complete window; verdicts follow the
    thresholds."""
    rng = np.random.default_rng(9)
    m = np.clip(rng.normal(0.92, 0.04, 137), 0, 1)
    out = il.weight_monitor(m, window=20)
    naive = np.array([m[k - 20:k].mean() for k in range(20, 138)])
    assert out.k.tolist() == list(range(20, 138)) and out.mean == pytest.approx(naive, abs=1e-12)
    expect = ["too tight" if v < 0.90 else "inert" if v > 0.9999 else "ok" for v in naive]
    assert out.verdict == expect
    assert il.weight_monitor([1.0] * 25, window=20).verdict == ["inert"] * 6
    assert il.weight_monitor([0.9] * 5, window=20).mean.shape == (0,)
