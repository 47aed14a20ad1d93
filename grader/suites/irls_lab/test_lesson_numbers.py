"""irls_lab hidden suite: the lesson's documented outputs.

Inputs are the lesson's (the four points of Chapter 3, the masking residuals,
the fitting bench of Chapter 4); expected values come from the reference.
Tests of a function built on earlier ones run gated: the earlier functions
are answered by the reference over the channel (``student.gated(...)``), and
starts are computed by the reference here, so one bug is charged once.
"""

import numpy as np
import pytest

from grader.harness import (
    FnRef,
    as_array,
    as_tuple,
    expect_array,
    expect_bool,
    expect_scalar,
    first,
)
from grader.suites.common import as_record

R3 = np.array([0.5, 2.0, 10.0])
FOUR_X = np.array([0.0, 1.0, 2.0, 3.0])
FOUR_Z = np.array([1.0, 3.0, 5.0, 0.0])
MASKING_R = np.array([0.10, -0.20, 0.15, -0.05, 3.00])
CONTAMINATED_R = np.array([-1.4, 0.7, 2.8, -2.1])
KERNELS = ("huber_rho", "huber_psi", "huber_weight", "cauchy_rho", "cauchy_psi", "cauchy_weight")


def _line(x):
    return np.column_stack([np.ones_like(x), x])


IRLS_FIELDS = ("theta", "w", "scale", "sweeps", "converged", "theta_trace", "sum_w_trace")


def _irls(got):
    return as_record(got, IRLS_FIELDS, "irls")


@pytest.mark.grade(points=3, timeout=10,
                   fail="a kernel is wrong at r = 0.5, 2 or 10 with delta = c = 1")
def test_three_costs_table(student, ref, credit):
    """Kernels: the table of the three costs at r = 0.5, 2, 10 (Huber psi capped at 1, Cauchy's
    redescends to 0.099)"""
    for name in KERNELS:
        credit.part(1, lambda name=name: expect_array(getattr(student, name)(R3, 1.0),
                                                      getattr(ref, name)(R3, 1.0), rtol=1e-9,
                                                      atol=1e-15, what=name), f"{name}() wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="mad_sigma() or the Huber weights on the masking example are wrong")
def test_masking_route_one(student, ref, credit):
    """mad_sigma(): the five masking residuals give s = 0.2224, and with delta = 1.345 s the
    outlier's weight is 0.0997"""
    credit.part(1, lambda: expect_scalar(student.mad_sigma(MASKING_R),
                                         ref.mad_sigma(MASKING_R), rtol=1e-9),
                "mad_sigma() wrong")
    s = ref.mad_sigma(MASKING_R)
    credit.part(1, lambda: expect_array(student.huber_weight(MASKING_R, 1.345 * s),
                                        ref.huber_weight(MASKING_R, 1.345 * s), rtol=1e-9),
                "huber_weight() at delta = 1.345 s wrong")


@pytest.mark.grade(points=2, timeout=10, fail="weighted_lstsq() on the lesson's lines: fit wrong")
def test_lines_and_slope_flip(student, ref, credit):
    """weighted_lstsq(): one weight of 0.01 swings the line to (1.0095, 1.9714); one outlier flips
    the slope to -0.1"""
    H3, z3, w3 = _line(np.array([0.0, 1.0, 2.0])), np.array([1.0, 3.0, 4.0]), np.array([1, 1, 0.01])
    credit.part(1, lambda: expect_array(student.weighted_lstsq(H3, z3, w3),
                                        ref.weighted_lstsq(H3, z3, w3), rtol=1e-9),
                "weights (1, 1, 0.01): fit wrong")
    H4 = _line(FOUR_X)
    credit.part(1, lambda: expect_array(student.weighted_lstsq(H4, FOUR_Z, np.ones(4)),
                                        ref.weighted_lstsq(H4, FOUR_Z, np.ones(4)), rtol=1e-9,
                                        atol=1e-12),
                "the four points with equal weights: fit wrong")


@pytest.mark.grade(points=3, timeout=15,
                   fail="irls() with Huber from the least-squares start on the four points: "
                        "sweeps wrong")
def test_huber_stalls_from_ols(student, ref, credit):
    """irls(): Huber (delta = 1) from the OLS start on the four points moves the slope only to
    -0.075, then stalls negative"""
    H = _line(FOUR_X)
    g = student.gated("weighted_lstsq", "mad_sigma")
    got = _irls(g.irls(H, FOUR_Z, FnRef("ref", "huber_weight"), 1.0, scale=1.0))
    exp = ref.irls(H, FOUR_Z, "huber", 1.0, scale=1.0)
    first_ok = credit.part(1, lambda: expect_array(as_array(got["theta_trace"], None)[0],
                                                   exp.theta_trace[0], rtol=1e-6),
                           "the first reweighted solve (2.2517, -0.0753) is wrong")
    credit.part(1, lambda: expect_array(got["theta"], exp.theta, rtol=1e-6, atol=1e-9),
                "the converged, still wrong, line is wrong")
    credit.part(1, first_ok and (lambda: expect_array(got["w"], exp.w, rtol=1e-6, atol=1e-9)),
                "the final weights are wrong")


# mad_sigma() of these four residuals is the public check's worked number: charged there
# once, so this test gates mad_sigma() and judges only the fit
@pytest.mark.grade(points=1, timeout=15,
                   fail="irls() with the MAD scale on the contaminated residuals: fit wrong")
def test_mad_inflated_delta(student, ref, credit):
    """The MAD of the contaminated residuals is 2.076, so delta = 1.345 s = 2.792 and Huber IRLS
    stays at the OLS fit (your mad_sigma() replaced by the reference)"""
    H = _line(FOUR_X)

    def fit():
        got = _irls(student.gated("weighted_lstsq", "mad_sigma")
                    .irls(H, FOUR_Z, FnRef("ref", "huber_weight"), 1.345, scale="mad"))
        exp = ref.irls(H, FOUR_Z, "huber", 1.345, scale="mad")
        expect_array(got["theta"], exp.theta, rtol=1e-6, atol=1e-9, what="theta")
        expect_array(got["w"], exp.w, rtol=1e-6, atol=1e-9, what="w")
    credit.part(1, fit, "Huber IRLS with the MAD scale: fit or weights wrong")


@pytest.mark.grade(points=3, timeout=15,
                   fail="lmeds_line() or Cauchy irls() from the consensus start: wrong")
def test_cauchy_from_consensus(student, ref, credit):
    """lmeds_line() picks (1, 2) on the four points; Cauchy IRLS (c = 1) from there recovers (1.100,
    1.848)"""
    credit.part(1, lambda: expect_array(student.lmeds_line(FOUR_X, FOUR_Z),
                                        ref.lmeds_line(FOUR_X, FOUR_Z), rtol=1e-9, atol=1e-12),
                "lmeds_line() did not find the consensus line")
    start = ref.lmeds_line(FOUR_X, FOUR_Z)
    H = _line(FOUR_X)
    got = _irls(student.gated("weighted_lstsq", "mad_sigma")
                .irls(H, FOUR_Z, FnRef("ref", "cauchy_weight"), 1.0, theta0=start, scale=1.0))
    exp = ref.irls(H, FOUR_Z, "cauchy", 1.0, theta0=start, scale=1.0)
    credit.part(1, lambda: expect_array(as_array(got["theta_trace"], None)[0],
                                        exp.theta_trace[0], rtol=1e-6),
                "the first reweight (1.0892, 1.8662) is wrong")
    credit.part(1, lambda: expect_array(got["theta"], exp.theta, rtol=1e-6, atol=1e-9),
                "the recovered line is wrong")


def _bench(ref, clean=False):
    x, z = ref.bench_points(clean=clean)
    return x, z, _line(x)


@pytest.mark.grade(points=3, timeout=15,
                   fail="irls() on the fitting bench: Huber fit, sweeps or sum of weights wrong")
def test_bench_huber_fit(student, ref, credit):
    """irls(): on the bench, Huber (delta = 1) from OLS reaches (1.064177, 1.989727) in 8 sweeps
    with sum(w) = 13.0753"""
    x, z, H = _bench(ref)
    got = _irls(student.gated("weighted_lstsq", "mad_sigma")
                .irls(H, z, FnRef("ref", "huber_weight"), 1.0, scale=1.0, iters=40, tol=1e-12))
    exp = ref.irls(H, z, "huber", 1.0, scale=1.0, iters=40, tol=1e-12)
    fit_ok = credit.part(2, lambda: expect_array(got["theta"], exp.theta, rtol=1e-8),
                         "the fit is wrong")

    def trace():
        expect_scalar(got["sweeps"], exp.sweeps, what="sweeps")
        expect_array(got["sum_w_trace"], exp.sum_w_trace, rtol=1e-6, what="sum_w_trace")
    credit.part(1, fit_ok and trace, "sweep count or the per-sweep sum of weights is wrong")


@pytest.mark.grade(points=2, timeout=15,
                   fail="shares() on the bench: the outlier's share of the pull is wrong")
def test_bench_shares(student, ref, credit):
    """shares(): at the bench's Huber fit (delta = 1) the outlier's shares of the intercept
    and slope pulls are the ones Chapter 4 prints"""
    x, z, H = _bench(ref)
    theta = ref.irls(H, z, "huber", 1.0, scale=1.0, iters=40, tol=1e-12).theta
    S = student.gated("huber_psi").shares(H, z, theta, "huber", 1.0)
    exp = ref.shares(H, z, theta, "huber", 1.0)
    credit.part(1, lambda: expect_array(as_array(S, exp.shape)[ref.BENCH_OUTLIER],
                                        exp[ref.BENCH_OUTLIER], rtol=1e-7),
                "the outlier's shares are wrong")
    credit.part(1, lambda: expect_array(S, exp, rtol=1e-7, atol=1e-12),
                "the other points' shares are wrong")


@pytest.mark.grade(points=2, timeout=15,
                   fail="frozen_offset() on the bench: offset or verdict wrong")
def test_bench_frozen_offset(student, ref, credit):
    """frozen_offset(): past delta the bench's outlier moves the fit by exactly (-0.092417,
    +0.003081), and that holds"""
    x, z, H = _bench(ref)
    got = as_tuple(student.gated("weighted_lstsq").frozen_offset(H, z, ref.BENCH_OUTLIER, 1.0), 2,
                   "frozen_offset")
    d, holds = ref.frozen_offset(H, z, ref.BENCH_OUTLIER, 1.0)
    d_ok = credit.part(2, lambda: expect_array(got[0], d, rtol=1e-8), "the offset is wrong")
    credit.part(1, d_ok and (lambda: expect_bool(got[1], holds)), "the holds verdict is wrong")
    d2 = ref.frozen_offset(H, z, ref.BENCH_OUTLIER, 0.5)[0]
    credit.part(1, lambda: expect_array(first(student.gated("weighted_lstsq")
                                              .frozen_offset(H, z, ref.BENCH_OUTLIER, 0.5)),
                                        d2, rtol=1e-8), "halving delta should halve the offset")


@pytest.mark.grade(points=2, timeout=30,
                   fail="basin_gap() on the bench at c = 0.2: costs or the cold-start fit wrong")
def test_bench_basin_gap(student, ref, credit):
    """basin_gap(): at c = 0.2 the Huber start costs 0.4794 and the outlier-line start 2.5997 at
    (-88.706, 18.573)"""
    x, z, H = _bench(ref)
    huber = ref.irls(H, z, "huber", 1.0, scale=1.0).theta
    cold = ref.two_point_line(x, z, 6, 7)
    got = student.gated("irls", "robust_cost").basin_gap(H, z, 0.2, huber, cold)
    exp = ref.basin_gap(H, z, 0.2, huber, cold)
    if not isinstance(got, dict):
        raise AssertionError("basin_gap did not return a dict")
    credit.part(1, lambda: (expect_scalar(got.get("J_a"), exp.J_a, rtol=1e-6),
                            expect_scalar(got.get("J_b"), exp.J_b, rtol=1e-6)),
                "the two costs are wrong")
    credit.part(1, lambda: (expect_array(got.get("theta_b"), exp.theta_b, rtol=1e-6),
                            expect_scalar(got.get("gap"), exp.gap, rtol=1e-6)),
                "the cold-start fit or the gap is wrong")


_BOUNDARY = {}      # the reference's answer on fixed inputs: computed once per process


@pytest.mark.grade(points=2, timeout=60, fail="basin_boundary() on the bench: boundary width wrong")
def test_bench_basin_boundary(student, ref):
    """basin_boundary(): bisecting c between 0.2 and 1.5 puts the second basin's edge at c = 0.528
    (your basin_gap replaced by the reference)"""
    x, z, H = _bench(ref)
    huber = ref.irls(H, z, "huber", 1.0, scale=1.0).theta
    cold = ref.two_point_line(x, z, 6, 7)
    if "bench" not in _BOUNDARY:
        _BOUNDARY["bench"] = ref.basin_boundary(H, z, huber, cold, 0.2, 1.5, xtol=1e-4)
    got = student.gated("basin_gap").basin_boundary(H, z, huber, cold, 0.2, 1.5, xtol=1e-4)
    expect_scalar(got, _BOUNDARY["bench"], rtol=0, atol=1e-4)


@pytest.mark.grade(points=2, timeout=15,
                   fail="weight_health() on the bench's weights: numbers or verdict wrong")
def test_weight_health_bench(student, ref, credit):
    """weight_health(): 13 weights of 1 and one of 0.0753 give mean 0.934 with 1 of 14
    down-weighted, as expected"""
    w = [1.0] * 13 + [0.0753]
    got = student.weight_health(w, expected_outlier_rate=1 / 14)
    exp = ref.weight_health(w, expected_outlier_rate=1 / 14)
    if not isinstance(got, dict):
        raise AssertionError("weight_health did not return a dict")
    nums = credit.part(2, lambda: [expect_scalar(got.get(k), getattr(exp, k), rtol=1e-9)
                                   for k in ("mean_weight", "n_eff_frac", "frac_downweighted")],
                       "mean weight, effective sample size or down-weighted fraction wrong")
    credit.part(1, nums and (lambda: expect_bool(got.get("looks_right"), exp.looks_right)),
                "the looks-right verdict is wrong")


@pytest.mark.grade(points=2, timeout=30,
                   fail="mean IRLS weight on the clean bench: wrong for some delta")
def test_delta_too_small_table(student, ref, credit):
    """On the clean bench the mean Huber weight is exactly 1 at delta = 1 and falls to 0.677 at
    delta = 0.2"""
    x, z, H = _bench(ref, clean=True)
    for delta in (1.0, 0.583, 0.471, 0.35, 0.2):
        def one(delta=delta):
            got = _irls(student.gated("weighted_lstsq", "mad_sigma")
                        .irls(H, z, FnRef("ref", "huber_weight"), delta, scale=1.0))
            exp = ref.irls(H, z, "huber", delta, scale=1.0)
            expect_scalar(float(np.mean(as_array(got["w"], exp.w.shape))), float(np.mean(exp.w)),
                          rtol=1e-7)
        credit.part(1, one, f"delta = {delta}: mean weight wrong")
