"""nis_lab hidden suite: the lesson's documented outputs.

Expected values are computed by the reference (``ref``) on the lesson's
inputs; the project's own tests check the reference against the lesson's
printed numbers.  The docstring of each test is its name in results.json.
"""

import numpy as np

from grader.harness import (as_tuple, expect_array, expect_bool, expect_scalar, spec)

P_2x2 = [[0.0100, 0.0040], [0.0040, 0.0025]]
E_2x2 = [-0.12, 0.15]
Y8 = [0.31, 0.28, 0.33, 0.25, -0.30, -0.27, -0.31, -0.29]


@spec(points=2, timeout=10, fail="nis() on the 2 cm claim (one scalar innovation): value wrong")
def test_two_cm_claim(student, ref):
    """nis(): the 2 cm claim -- 0.40 m observed against sigma = 2 cm -- gives 400"""
    expect_scalar(student.nis(0.40, 0.02 ** 2), ref.nis(0.40, 0.02 ** 2), rtol=1e-9,
                  what="nis(0.40, 0.02**2)")


@spec(points=2, timeout=10, fail="nees() on the lesson's 2x2 example: value wrong")
def test_two_by_two_nees(student, ref):
    """nees(): the lesson's 2x2 example gives 45"""
    expect_scalar(student.nees(E_2x2, P_2x2), ref.nees(E_2x2, P_2x2), rtol=1e-9,
                  what="nees(e, P)")


@spec(points=2, timeout=10, fail="whiten() on the lesson's 2x2 example: whitened vector wrong")
def test_two_by_two_whitened(student, ref):
    """whiten(): the lesson's 2x2 example whitens to (-1.2, 6.6)"""
    expect_array(student.whiten(E_2x2, P_2x2), ref.whiten(E_2x2, P_2x2), rtol=1e-9,
                 atol=1e-12, what="whiten(y, S)")


@spec(points=2, timeout=10, fail="nis_band(50, 1): band edges wrong")
def test_band_row_50_1(student, ref, credit):
    """nis_band(): the N = 50, m = 1 row of the band table (0.647, 1.428)"""
    got = as_tuple(student.nis_band(50, 1), 2, "nis_band(50, 1)")
    lo, hi = ref.nis_band(50, 1)
    credit.part(1, lambda: expect_scalar(got[0], lo, rtol=1e-6), "lower edge wrong")
    credit.part(1, lambda: expect_scalar(got[1], hi, rtol=1e-6), "upper edge wrong")


@spec(points=2, timeout=10, fail="whiteness() on the eight innovations: verdict or numbers wrong")
def test_eight_innovations(student, ref, credit):
    """whiteness(): the eight hand-worked innovations -- rho1 = 0.64 inside a 0.69 band: white"""
    got = as_tuple(student.whiteness(Y8), 3, "whiteness(y)")
    rho, thr, ok = ref.whiteness(Y8)
    credit.part(1, lambda: expect_scalar(got[0], rho, rtol=1e-9), "rho1 wrong")
    credit.part(1, lambda: expect_scalar(got[1], thr, rtol=1e-9), "threshold wrong")
    credit.part(1, lambda: expect_bool(got[2], ok), "white / not-white verdict wrong")
