"""wls_lab hidden suite: the lesson's documented outputs.

Inputs are the lesson's; expected values come from the reference (``ref``),
which the project's own tests check against the printed numbers.

A lesson's number can be typed in without any estimator (issue 27 item 12: a table of the
printed answers, zeros elsewhere, scored 25.7 of 47).  So each test's points for a worked
number are earned only if the same function, called the same way, is also right on a
fresh random problem of the same form (:func:`_fresh`: per-student inputs the student
cannot know); the random tests of the contract suite grade the function on its own.
"""

import numpy as np
import pytest

from grader.harness import as_tuple, expect_array
from grader.suites.common import spd

H3 = np.ones((3, 1))
Z3 = [10.20, 9.80, 12.00]
R3 = [0.1 ** 2, 0.1 ** 2, 1.0 ** 2]


def _pair(got, what):
    return as_tuple(got, 2, what)


def _fresh(student, ref, rng, form, n=None):
    """Is ``fn`` right on a random problem of the lesson's ``form``?  The lesson test's points
    go with it (a typed-in answer is right only on the lesson's inputs).

    form: "ols" wls(H, z); "wls" wls(H, z, R=(m,) variances); "map" wls(H, z, R, x0=, P0=);
    "sqrt" wls_sqrt(H, z, (m,) sigmas, x0=, sigma0=); "sqrt1" the same with one scalar sigma;
    "kalman" kalman_update(x, P, z, H, R).  Returns (estimate right, covariance right): a
    covariance bug must not cost the worked estimate's points, nor the reverse."""
    n = n or int(rng.integers(1, 4))
    m = int(rng.integers(n + 3, n + 9))
    H, z = rng.standard_normal((m, n)), rng.standard_normal(m)
    var, x0 = rng.uniform(0.05, 2.0, m), rng.standard_normal(n)
    s0 = rng.uniform(0.2, 3.0, n)
    call = {"ols": ("wls", (H, z), {}), "wls": ("wls", (H, z), {"R": var}),
            "map": ("wls", (H, z, var), {"x0": x0, "P0": spd(rng, n)}),
            "sqrt": ("wls_sqrt", (H, z, np.sqrt(var)), {"x0": x0, "sigma0": s0}),
            "sqrt1": ("wls_sqrt", (H, z, float(rng.uniform(0.05, 2.0))), {"x0": x0, "sigma0": s0}),
            "kalman": ("kalman_update", (x0, spd(rng, n), z[:n], rng.standard_normal((n, n)),
                                         spd(rng, n, scale=0.2)), {})}[form]
    name, args, kwargs = call
    xr, Pr = getattr(ref, name)(*args, **kwargs)
    try:
        x, P = _pair(getattr(student, name)(*args, **kwargs), name)
    except Exception:                   # any failure: no evidence the function works
        return False, False
    return _matches(x, xr), _matches(P, Pr)


def _matches(got, exp):
    try:
        expect_array(got, exp, rtol=1e-8, atol=1e-12)
    except Exception:
        return False
    return True


def _part(credit, ok, check, message):
    """One worked-number part, earned only when the fresh problem's matching output is right."""
    return credit.part(1, check if ok else False, message if ok else f"{message}: {FRESH}")


FRESH = "the same call on a fresh random problem is wrong, so the worked number earns nothing"


@pytest.mark.grade(points=2, timeout=10,
                   fail="wls() on the three rangefinders with no R (OLS): estimate wrong")
def test_three_sensors_ols(student, ref, rng):
    """wls(): the three rangefinders, every sensor trusted equally (OLS), give 10.667 m"""
    assert _fresh(student, ref, rng, "ols")[0], f"wls(): {FRESH}"
    x, _ = _pair(student.wls(H3, Z3), "wls")
    expect_array(x, ref.wls(H3, Z3)[0], rtol=1e-9, what="x_hat")


@pytest.mark.grade(points=2, timeout=10,
                   fail="wls() on the three rangefinders with their R (WLS): estimate or sigma "
                        "wrong")
def test_three_sensors_wls(student, ref, credit, rng):
    """wls(): weighting the three rangefinders by 1/sigma^2 gives 10.010 m with sigma 0.0705 m"""
    okx, okp = _fresh(student, ref, rng, "wls")
    x, P = _pair(student.wls(H3, Z3, R=R3), "wls")
    xr, Pr = ref.wls(H3, Z3, R=R3)
    _part(credit, okx, lambda: expect_array(x, xr, rtol=1e-9, what="x_hat"), "estimate wrong")
    _part(credit, okp, lambda: expect_array(P, Pr, rtol=1e-9, what="P_hat"),
          "covariance (sigma) wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="wls() with the prior from the previous step (MAP): estimate or sigma "
                        "wrong")
def test_three_sensors_map(student, ref, credit, rng):
    """wls(): adding the prior N(9.50, 0.20^2) gives the MAP estimate 9.954 m with sigma 0.0665 m"""
    okx, okp = _fresh(student, ref, rng, "map")
    x, P = _pair(student.wls(H3, Z3, R3, x0=[9.5], P0=[[0.04]]), "wls")
    xr, Pr = ref.wls(H3, Z3, R3, x0=[9.5], P0=[[0.04]])
    _part(credit, okx, lambda: expect_array(x, xr, rtol=1e-9, what="x_hat"), "estimate wrong")
    _part(credit, okp, lambda: expect_array(P, Pr, rtol=1e-9, what="P_hat"),
          "covariance (sigma) wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="wls_sqrt() on the three rangefinders with the prior: estimate or sigma "
                        "wrong")
def test_three_sensors_sqrt(student, ref, credit, rng):
    """wls_sqrt(): the same MAP problem as stacked whitened rows gives 9.954 m, sigma 0.0665 m"""
    okx, okp = _fresh(student, ref, rng, "sqrt")
    x, P = _pair(student.wls_sqrt(H3, Z3, [0.1, 0.1, 1.0], x0=[9.5], sigma0=[0.2]), "wls_sqrt")
    xr, Pr = ref.wls_sqrt(H3, Z3, [0.1, 0.1, 1.0], x0=[9.5], sigma0=[0.2])
    _part(credit, okx, lambda: expect_array(x, xr, rtol=1e-9, what="x_hat"), "estimate wrong")
    _part(credit, okp, lambda: expect_array(P, Pr, rtol=1e-9, what="P_hat"),
          "covariance (sigma) wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="kalman_update() on the scalar MAP-vs-Kalman example: posterior wrong")
def test_map_is_kalman_scalar(student, ref, credit, rng):
    """kalman_update(): prior 0 (sigma 1), z = 4 (sigma 0.5) gives 3.2 with variance 0.20, as MAP
    does"""
    x, P = _pair(student.kalman_update([0.0], [[1.0]], [4.0], [[1.0]], [[0.25]]), "kalman_update")
    xr, Pr = ref.kalman_update([0.0], [[1.0]], [4.0], [[1.0]], [[0.25]])
    okx, okp = _fresh(student, ref, rng, "kalman", n=1)
    _part(credit, okx, lambda: expect_array(x, xr, rtol=1e-9, what="x_post"),
          "posterior mean wrong")
    _part(credit, okp, lambda: expect_array(P, Pr, rtol=1e-9, what="P_post"),
          "posterior variance wrong")


LINE_H = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]])
LINE_Z = np.array([1.0, 3.0, 4.0])


@pytest.mark.grade(points=2, timeout=10, fail="wls() on the lesson's three-point line: fit wrong")
def test_line_fits(student, ref, credit, rng):
    """wls(): the three-point line fits (1.167, 1.500); down-weighting the third point to 0.01
    gives (1.010, 1.971)"""
    x, _ = _pair(student.wls(LINE_H, LINE_Z), "wls")
    _part(credit, _fresh(student, ref, rng, "ols", n=2)[0],
          lambda: expect_array(x, ref.wls(LINE_H, LINE_Z)[0], rtol=1e-9, what="theta"),
          "equal weights: fit wrong")
    R = [1.0, 1.0, 100.0]                         # weight 0.01 is a variance of 100
    xw, _ = _pair(student.wls(LINE_H, LINE_Z, R=R), "wls")
    _part(credit, _fresh(student, ref, rng, "wls", n=2)[0],
          lambda: expect_array(xw, ref.wls(LINE_H, LINE_Z, R=R)[0], rtol=1e-9, what="theta"),
          "weights (1, 1, 0.01): fit wrong")


@pytest.mark.grade(points=2, timeout=10, fail="wls() on the one-outlier line: fit wrong")
def test_one_outlier_slope_flip(student, ref, rng):
    """wls(): one outlier in four points flips the slope sign -- the OLS fit is (2.400, -0.100)"""
    assert _fresh(student, ref, rng, "ols", n=2)[0], f"wls(): {FRESH}"
    H = np.column_stack([np.ones(4), np.arange(4.0)])
    z = np.array([1.0, 3.0, 5.0, 0.0])
    x, _ = _pair(student.wls(H, z), "wls")
    expect_array(x, ref.wls(H, z)[0], rtol=1e-9, atol=1e-12, what="theta")


@pytest.mark.grade(points=2, timeout=10,
                   fail="wls_sqrt() with a prior worth four measurements: fit wrong")
def test_prior_worth_four(student, ref, credit, rng):
    """wls_sqrt(): a line from four sigma = 0.1 points with a sigma0 = 0.05 prior, and with a
    weak sigma0 = 10 one"""
    H = np.column_stack([np.ones(4), np.array([0.0, 1.0, 2.0, 3.0])])
    z = np.array([1.05, 2.96, 5.02, 6.97])
    ok = all(_fresh(student, ref, rng, "sqrt1", n=2))
    for s0 in (10.0, 0.05):
        def one(s0=s0):
            x, P = _pair(student.wls_sqrt(H, z, 0.1, x0=[0.0, 0.0], sigma0=[s0, s0]), "wls_sqrt")
            xr, Pr = ref.wls_sqrt(H, z, 0.1, x0=[0.0, 0.0], sigma0=[s0, s0])
            expect_array(x, xr, rtol=1e-9, atol=1e-12, what="x_hat")
            expect_array(P, Pr, rtol=1e-8, atol=1e-14, what="P_hat")
        _part(credit, ok, one, f"prior sigma0 = {s0:g}: fit or covariance wrong")
