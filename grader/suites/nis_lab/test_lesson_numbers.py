"""nis_lab hidden suite: the lesson's documented outputs.

Expected values are computed by the reference (``ref``) on the lesson's
inputs; the project's own tests check the reference against the lesson's
printed numbers.  The docstring of each test is its name in results.json.
"""

import numpy as np
import pytest

from grader.harness import as_tuple, expect_array, expect_bool, expect_scalar
from grader.suites.common import as_record

WHITENESS = ("rho1", "threshold", "is_white")

P_2x2 = [[0.0100, 0.0040], [0.0040, 0.0025]]
E_2x2 = [-0.12, 0.15]
Y8 = [0.31, 0.28, 0.33, 0.25, -0.30, -0.27, -0.31, -0.29]


@pytest.mark.grade(points=2, timeout=10,
                   fail="nis() on the 2 cm claim (one scalar innovation): value wrong")
def test_two_cm_claim(student, ref):
    """nis(): the 2 cm claim -- 0.40 m observed against sigma = 2 cm -- gives 400"""
    expect_scalar(student.nis(0.40, 0.02 ** 2), ref.nis(0.40, 0.02 ** 2), rtol=1e-9,
                  what="nis(0.40, 0.02**2)")


@pytest.mark.grade(points=2, timeout=10, fail="nees() on the lesson's 2x2 example: value wrong")
def test_two_by_two_nees(student, ref):
    """nees(): the lesson's 2x2 example gives 45"""
    expect_scalar(student.nees(E_2x2, P_2x2), ref.nees(E_2x2, P_2x2), rtol=1e-9,
                  what="nees(e, P)")


@pytest.mark.grade(points=2, timeout=10,
                   fail="whiten() on the lesson's 2x2 example: whitened vector wrong")
def test_two_by_two_whitened(student, ref):
    """whiten(): the lesson's 2x2 example whitens to (-1.2, 6.6)"""
    expect_array(student.whiten(E_2x2, P_2x2), ref.whiten(E_2x2, P_2x2), rtol=1e-9,
                 atol=1e-12, what="whiten(y, S)")


@pytest.mark.grade(points=2, timeout=10,
                   fail="whiteness() on the eight innovations: verdict or numbers wrong")
def test_eight_innovations(student, ref, credit):
    """whiteness(): the eight hand-worked innovations -- rho1 = 0.64 inside a 0.69 band: white"""
    got = as_record(student.whiteness(Y8), WHITENESS, "whiteness(y)")
    exp = ref.whiteness(Y8)
    rho_ok = credit.part(1, lambda: expect_scalar(got["rho1"], exp.rho1, rtol=1e-9, what="rho1"),
                         "rho1 wrong")
    thr_ok = credit.part(1, lambda: expect_scalar(got["threshold"], exp.threshold, rtol=1e-9),
                         "threshold wrong")
    # a verdict can be guessed; it counts only on top of the right numbers
    credit.part(1, rho_ok and thr_ok and (lambda: expect_bool(got["is_white"], exp.is_white)),
                "white / not-white verdict wrong")


@pytest.mark.grade(points=1, timeout=10, fail="nis() on the lesson's 2x2 example: value wrong")
def test_two_by_two_nis(student, ref):
    """nis(): the same 2x2 example read as an innovation is also 45"""
    expect_scalar(student.nis(E_2x2, P_2x2), ref.nis(E_2x2, P_2x2), rtol=1e-9, what="nis(y, S)")


# The lesson's band table without (50, 1) and (50, 2): the public check of nis_band()
# already charges those two rows, and one wrong number is charged once
BAND_ROWS = [(30, 1), (100, 2), (500, 1), (50, 6)]


@pytest.mark.grade(points=2, timeout=15,
                   fail="nis_band(): a row of the lesson's band table is wrong")
def test_band_table(student, ref, credit):
    """nis_band(): the band table's rows beyond the public check's N = 50, (30, 1) to (50, 6)"""
    for N, m in BAND_ROWS:
        def row(N=N, m=m):
            got = as_tuple(student.nis_band(N, m), 2, "nis_band")
            lo, hi = ref.nis_band(N, m)
            expect_scalar(got[0], lo, rtol=1e-6, what="lower edge")
            expect_scalar(got[1], hi, rtol=1e-6, what="upper edge")
        credit.part(1, row, f"nis_band({N}, {m}) wrong")


@pytest.mark.grade(points=2, timeout=10, fail="nis_band_wh(): the Wilson-Hilferty band is wrong")
def test_band_wilson_hilferty(student, ref, credit):
    """nis_band_wh(): the N = 50, m = 1 row without SciPy (0.647, 1.4285), and the other rows"""
    for N, m in BAND_ROWS:
        def row(N=N, m=m):
            got = as_tuple(student.nis_band_wh(N, m), 2, "nis_band_wh")
            lo, hi = ref.nis_band_wh(N, m)
            expect_scalar(got[0], lo, rtol=1e-9, what="lower edge")
            expect_scalar(got[1], hi, rtol=1e-9, what="upper edge")
        credit.part(3 if (N, m) == (50, 1) else 1, row, f"nis_band_wh({N}, {m}) wrong")


def _ar1_innovations():
    """The lesson's 200-sample AR(1) innovation (phi = 0.64, seed 0), and a healthy draw."""
    draws = np.random.default_rng(0)
    shocks = draws.standard_normal(200) * np.sqrt(1 - 0.64 ** 2)
    shocks[0] = 0.0                                   # the sequence starts at zero
    stale = np.empty(200)
    stale[0] = shocks[0]
    for k in range(1, 200):                           # one pole at phi = 0.64 (no SciPy
        stale[k] = 0.64 * stale[k - 1] + shocks[k]    # signal import: 0.7 s of a cold grade)
    return 0.30 * stale, draws.standard_normal(200)


@pytest.mark.grade(points=2, timeout=10,
                   fail="whiteness() on the 200-sample AR(1) log: verdict or numbers wrong")
def test_ar1_convicted(student, ref, credit):
    """whiteness(): 200 samples of the phi = 0.64 defect are convicted; a healthy draw is not"""
    bad, good = _ar1_innovations()
    for y, label in ((bad, "the AR(1) log"), (good, "the healthy log")):
        def one(y=y):
            got = as_record(student.whiteness(y), WHITENESS, "whiteness")
            exp = ref.whiteness(y)
            expect_scalar(got["rho1"], exp.rho1, rtol=1e-9, what="rho1")
            expect_scalar(got["threshold"], exp.threshold, rtol=1e-9, what="threshold")
            expect_bool(got["is_white"], exp.is_white, what="is_white")
        credit.part(1, one, f"whiteness() on {label} wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="rolling_nis() on 50 copies of the 2 cm claim: window wrong")
def test_rolling_two_cm(student, ref, credit):
    """rolling_nis(): fifty copies of the 2 cm claim give one window at 400, outside the band"""
    Y, S = [[0.40]] * 50, [[0.0004]]
    got = as_record(student.gated("nis_band").rolling_nis(Y, S, N=50), ("k", "mean", "inside"),
                    "rolling_nis")
    exp = ref.rolling_nis(Y, S, N=50)
    credit.part(1, lambda: expect_array(got["k"], exp.k, what="k", kind="i"),
                "window end index wrong")
    mean_ok = credit.part(2, lambda: expect_array(got["mean"], exp.mean, rtol=1e-9, what="mean"),
                          "window mean wrong")
    credit.part(1, mean_ok and (lambda: expect_array(got["inside"], exp.inside, what="inside",
                                                     kind="b")),
                "inside-band verdict wrong")


@pytest.mark.grade(points=2, timeout=10,
                   fail="gate_batch() on the lesson's lidar gate example: decision wrong")
def test_drill_gate(student, ref, credit):
    """gate_batch(): the drill's lidar gate -- d2 = 2.50 kept, 9.25 rejected at 5.991"""
    Y = [[0.30, 0.05], [0.60, 0.05]]
    S = [[0.04, 0.0], [0.0, 0.01]]
    got = as_tuple(student.gate_batch(Y, S), 2, "gate_batch")
    d2, keep = ref.gate_batch(Y, S)
    d2_ok = credit.part(1, lambda: expect_array(got[0], d2, rtol=1e-9, what="d2"), "d2 wrong")
    credit.part(1, d2_ok and (lambda: expect_array(got[1], keep, what="keep", kind="b")),
                "keep decisions wrong")
