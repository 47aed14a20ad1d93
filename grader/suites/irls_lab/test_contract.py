"""irls_lab hidden suite: shapes, r = 0, bad inputs, conditioning, randomised properties."""

import numpy as np
import pytest

from grader.harness import (
    FnRef,
    as_array,
    as_float,
    as_tuple,
    expect_answer,
    expect_array,
    expect_bool,
    expect_raises,
    expect_scalar,
)
from grader.suites.common import as_record

LinAlgError = np.linalg.LinAlgError
KERNELS = ("huber_rho", "huber_psi", "huber_weight", "cauchy_rho", "cauchy_psi", "cauchy_weight")


def _line(x):
    return np.column_stack([np.ones_like(x), x])


def _contaminated_line(rng, N=None, rate=0.15, noise=0.3):
    N = N or int(rng.integers(20, 60))
    x = np.sort(rng.uniform(0.0, 10.0, N))
    a, b = rng.uniform(-2, 2), rng.uniform(0.5, 3.0)
    z = a + b * x + noise * rng.standard_normal(N)
    bad = rng.choice(N, max(1, int(rate * N)), replace=False)
    z[bad] += rng.choice([-1, 1], bad.size) * rng.uniform(5, 15, bad.size)
    return x, z


@pytest.mark.grade(points=1, timeout=10, fail="two_point_line(): wrong return type or shape")
def test_two_point_line_type(student, rng):
    """two_point_line(): a (2,) float64 array (intercept, slope): a list where the docstring
    promises an array costs this test, once, as in the other labs"""
    x, z = rng.uniform(-5.0, 5.0, 6), rng.standard_normal(6)
    as_array(student.two_point_line(x, z, 1, 4), (2,), "two_point_line", strict=True)


@pytest.mark.grade(points=2, timeout=10, fail="a kernel returns the wrong type or shape")
def test_kernel_shapes(student, rng, credit):
    """Kernels: a float for a scalar residual, an array of the residuals' shape for an array"""
    r = rng.standard_normal((3, 4))
    for name in KERNELS:
        def one(name=name):
            as_float(getattr(student, name)(0.7, 1.3))
            as_array(getattr(student, name)(r, 1.3), (3, 4), strict=True)
        credit.part(1, one, f"{name}(): type or shape wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="a kernel is wrong at r = 0 (w(0) must be 1, with no division by zero)")
def test_kernels_at_zero(student, ref, credit):
    """Kernels at r = 0: rho = 0, psi = 0 and w = 1, alone and inside an array"""
    r = np.array([0.0, 0.0, 1.5, -0.0])
    zeros = r == 0.0
    for name in KERNELS:
        def one(name=name):
            fn, exact = getattr(student, name), getattr(ref, name)
            expect_scalar(fn(0.0, 1.345), exact(0.0, 1.345), rtol=0, atol=0,
                          what=f"{name}(0.0)")
            # inside an array only the zeros are judged here (1.5 is the random tests')
            got = as_array(fn(r, 1.345), r.shape, f"{name}(array)")
            expect_array(got[zeros], exact(r, 1.345)[zeros], rtol=1e-12,
                         what=f"{name}() at the zeros of an array")
        credit.part(1, one, f"{name}() at r = 0 wrong")


@pytest.mark.grade(points=3, timeout=15, fail="a kernel is wrong on random residuals")
def test_kernels_random(student, ref, rng, credit):
    """Kernels on random residuals and random widths, against the reference"""
    r = rng.standard_normal(200) * rng.uniform(0.5, 5.0)
    tune = float(rng.uniform(0.3, 3.0))
    for name in KERNELS:
        credit.part(1, lambda name=name: expect_array(getattr(student, name)(r, tune),
                                                      getattr(ref, name)(r, tune), rtol=1e-9,
                                                      atol=1e-14), f"{name}() wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="kernels must raise ValueError for a non-positive delta or c")
def test_kernels_reject_bad_tune(student, ref, credit):
    """Kernels raise ValueError for delta <= 0 or c <= 0 (and still answer a valid one)"""
    for name in ("huber_weight", "cauchy_weight"):
        def one(name=name):
            fn = getattr(student, name)
            expect_answer(fn(2.0, 1.0), what=f"{name}(2.0, 1.0)")
            expect_raises(ValueError, fn, 2.0, 0.0, what=name)
            expect_raises(ValueError, fn, 2.0, -1.0, what=name)
        credit.part(1, one, f"{name}(): a zero or negative width must raise ValueError "
                            "(and a positive one give a weight)")


@pytest.mark.grade(points=2, timeout=10, fail="mad_sigma() wrong on random residuals")
def test_mad_random(student, ref, rng, credit):
    """mad_sigma(): random residual vectors of odd and even length, with outliers"""
    for N in (int(rng.integers(5, 50)) * 2 + 1, int(rng.integers(5, 50)) * 2):
        r = rng.standard_normal(N)
        r[: N // 8] += 20.0
        credit.part(1, lambda r=r: expect_scalar(student.mad_sigma(r), ref.mad_sigma(r), rtol=1e-9),
                    f"wrong for N = {N}")


@pytest.mark.grade(points=2, timeout=10, fail="weighted_lstsq() wrong on random problems")
def test_weighted_lstsq_random(student, ref, rng):
    """weighted_lstsq(): random designs and weights, some of them zero"""
    N, p = int(rng.integers(8, 40)), int(rng.integers(2, 5))
    H, z = rng.standard_normal((N, p)), rng.standard_normal(N)
    w = rng.uniform(0, 1, N)
    w[rng.choice(N, N // 5, replace=False)] = 0.0
    expect_array(student.weighted_lstsq(H, z, w), ref.weighted_lstsq(H, z, w), rtol=1e-8,
                 atol=1e-12)


@pytest.mark.grade(points=2, timeout=10,
                   fail="weighted_lstsq() on an ill-conditioned design: digits lost")
def test_weighted_lstsq_keeps_digits(student, ref, rng):
    """weighted_lstsq() on a design with condition number 1e8 keeps the digits QR keeps (H^T W H
    would lose them)"""
    N, p = 30, 3
    U, _ = np.linalg.qr(rng.standard_normal((N, p)))
    V, _ = np.linalg.qr(rng.standard_normal((p, p)))
    H = (U * np.geomspace(1.0, 1e-8, p)) @ V.T
    theta = rng.standard_normal(p)
    z, w = H @ theta, rng.uniform(0.5, 1.0, N)
    exp = ref.weighted_lstsq(H, z, w)
    got = as_array(student.weighted_lstsq(H, z, w), exp.shape)
    assert np.linalg.norm(got - exp) / np.linalg.norm(exp) < 1e-5, "digits lost"


@pytest.mark.grade(points=2, timeout=10, fail="weighted_lstsq() / irls(): bad inputs must raise")
def test_bad_inputs(student, ref, rng, credit):
    """weighted_lstsq() raises LinAlgError when fewer than p rows carry weight, ValueError on
    mismatched shapes"""
    H, z = _line(np.arange(6.0)), rng.standard_normal(6)
    w = np.ones(6)

    def rank():
        expect_answer(student.weighted_lstsq(H, z, w), (2,), "weighted_lstsq on valid input")
        expect_raises(LinAlgError, student.weighted_lstsq, H, z, np.eye(6)[0],
                      what="weighted_lstsq")

    def shapes():
        expect_answer(student.weighted_lstsq(H, z, w), (2,), "weighted_lstsq on valid input")
        expect_raises(ValueError, student.weighted_lstsq, H, z[:5], w, what="weighted_lstsq")
        expect_raises(ValueError, student.weighted_lstsq, H, z, -w, what="weighted_lstsq")

    credit.part(1, rank, "one weighted row cannot fit a line: must raise LinAlgError")
    credit.part(1, shapes, "mismatched shapes or negative weights must raise ValueError")


IRLS_FIELDS = ("theta", "w", "scale", "sweeps", "converged", "theta_trace", "sum_w_trace")


@pytest.mark.grade(points=2, timeout=15, fail="irls(): wrong return types or trace shapes")
def test_irls_contract(student, rng):
    """irls() returns an IRLSResult: theta (p,), w (N,), scale float, sweeps int, converged bool,
    theta_trace (sweeps, p), sum_w_trace (sweeps,)"""
    x, z = _contaminated_line(rng)
    N = x.size
    got = as_record(student.gated("weighted_lstsq", "mad_sigma")
                    .irls(_line(x), z, FnRef("ref", "huber_weight"), 1.345), IRLS_FIELDS, "irls",
                    strict=True)
    as_array(got["theta"], (2,), "theta", strict=True)
    as_array(got["w"], (N,), "w", strict=True)
    as_float(got["scale"], "scale")
    sweeps = got["sweeps"]
    if isinstance(sweeps, bool) or not isinstance(sweeps, (int, np.integer)):
        raise AssertionError("sweeps is not an int")
    as_array(got["theta_trace"], (int(sweeps), 2), "theta_trace", strict=True)
    as_array(got["sum_w_trace"], (int(sweeps),), "sum_w_trace", strict=True)
    assert isinstance(got["converged"], (bool, np.bool_)), "converged is not a bool"


@pytest.mark.grade(points=3, timeout=20, fail="irls() wrong on random contaminated lines")
def test_irls_random(student, ref, rng, credit):
    """irls() on random lines with 15 % outliers: Huber from OLS and Cauchy from a consensus start,
    MAD scale"""
    x, z = _contaminated_line(rng)
    H = _line(x)
    g = student.gated("weighted_lstsq", "mad_sigma")
    start = ref.lmeds_line(x, z)
    for kernel, tune, theta0 in (("huber", 1.345, None), ("cauchy", 2.3849, start)):
        def one(kernel=kernel, tune=tune, theta0=theta0):
            got = as_record(g.irls(H, z, FnRef("ref", f"{kernel}_weight"), tune, theta0=theta0,
                                   iters=200, tol=1e-11), IRLS_FIELDS, "irls")
            exp = ref.irls(H, z, kernel, tune, theta0=theta0, iters=200, tol=1e-11)
            expect_array(got["theta"], exp.theta, rtol=1e-6, atol=1e-8, what="theta")
            expect_array(got["w"], exp.w, rtol=1e-5, atol=1e-8, what="w")
        credit.part(1, one, f"{kernel}: fit or weights wrong")

    def by_name():           # the kernel may also be given by name, with the student's own kernels
        got = as_record(student.gated("weighted_lstsq", "mad_sigma", "huber_weight")
                        .irls(H, z, "huber", 1.345, iters=200, tol=1e-11), IRLS_FIELDS, "irls")
        expect_array(got["theta"], ref.irls(H, z, "huber", 1.345, iters=200, tol=1e-11).theta,
                     rtol=1e-6, atol=1e-8)
    credit.part(1, by_name, "kernel given by name: fit wrong")


@pytest.mark.grade(points=2, timeout=15,
                   fail="lmeds_line() / two_point_line() wrong on random data")
def test_consensus_random(student, ref, rng, credit):
    """lmeds_line() is deterministic and matches the reference on random contaminated lines;
    two_point_line() is exact"""
    x, z = _contaminated_line(rng, N=int(rng.integers(10, 40)), rate=0.3)
    i, j = sorted(rng.choice(x.size, 2, replace=False).tolist())
    credit.part(1, lambda: expect_array(student.lmeds_line(x, z), ref.lmeds_line(x, z),
                                        rtol=1e-9, atol=1e-12), "lmeds_line() wrong")
    credit.part(1, lambda: expect_array(student.two_point_line(x, z, i, j),
                                        ref.two_point_line(x, z, i, j), rtol=1e-9, atol=1e-12),
                "two_point_line() wrong")


@pytest.mark.grade(points=2, timeout=15, fail="shares() / robust_cost() wrong on random data")
def test_instruments_random(student, ref, rng, credit):
    """shares() columns sum to 1 and match the reference; robust_cost() matches for l2, Huber and
    Cauchy"""
    x, z = _contaminated_line(rng)
    H = _line(x)
    theta = ref.irls(H, z, "huber", 1.0, scale=1.0).theta
    for kernel in ("l2", "huber", "cauchy"):
        credit.part(1, lambda kernel=kernel: expect_array(
            student.shares(H, z, theta, kernel, 1.0), ref.shares(H, z, theta, kernel, 1.0),
            rtol=1e-8, atol=1e-12), f"shares() with {kernel} wrong")
        credit.part(1, lambda kernel=kernel: expect_scalar(
            student.robust_cost(H, z, theta, kernel, 1.0),
            ref.robust_cost(H, z, theta, kernel, 1.0), rtol=1e-9),
            f"robust_cost() with {kernel} wrong")


@pytest.mark.grade(points=2, timeout=15, fail="frozen_offset() wrong on another data set")
def test_frozen_offset_random(student, ref, rng):
    """frozen_offset(): a random clean line with one far outlier, at a random delta"""
    x = np.linspace(0.0, 10.0, int(rng.integers(10, 25)))
    z = 1.0 + 2.0 * x + 0.1 * rng.standard_normal(x.size)
    k = int(rng.integers(0, x.size))
    z[k] -= 12.0
    delta = float(rng.uniform(0.5, 1.5))
    got = as_tuple(student.gated("weighted_lstsq").frozen_offset(_line(x), z, k, delta), 2,
                   "frozen_offset")
    d, holds = ref.frozen_offset(_line(x), z, k, delta)
    expect_array(got[0], d, rtol=1e-8, atol=1e-12)
    expect_bool(got[1], holds)


@pytest.mark.grade(points=2, timeout=15,
                   fail="weight_health() / weight_monitor() wrong on random inputs")
def test_weight_monitors_random(student, ref, rng, credit):
    """weight_health() on random weights; weight_monitor() windows on a random mean-weight log"""
    w = np.clip(rng.uniform(0.0, 1.3, int(rng.integers(10, 60))), 0.0, 1.0)
    rate = float(rng.uniform(0.0, 0.4))

    def health():
        got = student.weight_health(w, rate)
        exp = ref.weight_health(w, rate)
        assert isinstance(got, dict), "not a dict"
        for key in ("mean_weight", "n_eff_frac", "frac_downweighted"):
            expect_scalar(got.get(key), getattr(exp, key), rtol=1e-9)
        expect_bool(got.get("looks_right"), exp.looks_right, what="looks_right")

    def monitor():
        m = np.clip(0.93 + 0.05 * rng.standard_normal(int(rng.integers(30, 90))), 0.0, 1.0)
        window = int(rng.integers(3, 15))
        got = student.weight_monitor(m, window)
        exp = ref.weight_monitor(m, window)
        assert isinstance(got, dict), "not a dict"
        expect_array(got.get("k"), exp.k, kind="i", what="k")
        expect_array(got.get("mean"), exp.mean, rtol=1e-9, what="mean")
        assert list(got.get("verdict", [])) == exp.verdict, "verdicts wrong"

    credit.part(1, health, "weight_health() wrong")
    credit.part(1, monitor, "weight_monitor() wrong")


@pytest.mark.grade(points=1, timeout=30,
                   fail="weighted_lstsq(): a dense N x N weight matrix was built (scale the rows "
                        "by sqrt(w) instead)")
def test_no_dense_weights(student, rng):
    """weighted_lstsq() on N = 40 000 rows answers within the memory limit: a dense diag(w) would
    need 12.8 GB"""
    N = 40_000
    x = rng.uniform(0.0, 10.0, N)
    z = 1.0 + 2.0 * x + rng.standard_normal(N)
    # only the answer's shape is judged here: the value is the other tests'
    expect_answer(student.weighted_lstsq(_line(x), z, rng.uniform(0.1, 1.0, N)), (2,),
                  "weighted_lstsq with 40 000 rows")


@pytest.mark.grade(points=2, timeout=30, fail="basin_fold(): the fold width or estimate is wrong")
def test_basin_fold(student, ref, credit):
    """basin_fold() on the bench from the outlier-line start at c0 = 0.45 (your irls() and
    weighted_lstsq() replaced by the reference)"""
    x, z = ref.bench_points()
    H = _line(x)
    start = ref.two_point_line(x, z, 6, 7)
    got = as_tuple(student.gated("irls", "weighted_lstsq").basin_fold(H, z, start, 0.45), 2,
                   "basin_fold")
    c_star, theta_star = ref.basin_fold(H, z, start, 0.45)
    credit.part(1, lambda: expect_scalar(got[0], c_star, rtol=1e-6, what="c_star"),
                "fold width c_star wrong")
    credit.part(1, lambda: expect_array(got[1], theta_star, rtol=1e-5, atol=1e-8,
                                        what="theta_star"), "estimate at the fold wrong")
