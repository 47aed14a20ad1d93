"""Chapter 3's ledger against the lesson's text and against exact arithmetic done here.

The generic ledger tests (tests/book) check that every verdict follows from
its numbers.  These check what is particular to Chapter 3: that every number
the lesson prints in the chapter is in the ledger (read from the lesson's
text, not from the chapter), that the hand computations agree with exact
rational arithmetic, and that the chapter's conclusions survive fresh draws.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from fractions import Fraction as Fr

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import norm

from course.paths import ROOT

# The lesson sits in ../shared beside the repository (or beside a worktree's parent).
SEED = next((d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt" for d in ROOT.parents
             if (d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt").exists()),
            ROOT.parent / "shared" / "seed" / "000_addc9ce4a4578cfb.txt")
# Every distinct number token of the lesson's "Chapter 3: Outliers & Robust Cost Functions"
# (from its heading to Chapter 4's), read once from the lesson's text; the lesson is not part of
# the repository, so the tokens are kept here and re-read when the lesson is at hand.
LESSON_TOKENS = (
    "\u221254", "\u221227.54", "\u221217.2857", "\u22127", "\u22126", "\u22123.1429",
    "\u22123.06", "\u22122.1", "\u22122", "\u22121.4", "-1", "\u22120.5442", "\u22120.35",
    "\u22120.1", "\u22120.100", "\u22120.0753", "\u22120.075", "\u22120.050", "0", "0.02",
    "0.050", "0.06", "0.099", "0.09901", "0.10", "0.100", "0.102", "0.15", "0.18", "0.35",
    "0.3571", "0.4762", "0.5", "0.50", "0.6745", "+0.7", "0.7", "0.7143", "00.7143", "0.75",
    "0.994", "0.999", "1", "1.0", "1.0000", "1.05", "1.0892", "1.0986", "1.1", "1.100",
    "1.1001", "1.3", "1.345", "1.4", "1.40", "1.4286", "1.4826", "1.75", "1.7857", "1.848",
    "1.8511", "1.866", "1.8662", "+2", "2", "2.0", "2.000", "2.02", "2.067", "2.076", "2.1",
    "2.2", "2.2517", "2.3", "2.3076", "2.3849", "2.4", "2.400", "2.5476", "2.792", "+2.8",
    "2.8", "3", "3.0000", "3.02", "3.06", "3.062", "3.1429", "3.14292", "3.15", "3.5714", "4",
    "4.2857", "4.6151", "4.685", "5", "5.18", "5.5", "5.5000", "6", "6.28", "6.2800", "6.5714",
    "6.7143", "6.84", "7", "7.2277", "9", "9.3636", "9.8776", "10", "10.050", "11.0000",
    "11.72", "12", "012.4", "13", "14", "15", "15.6436", "16.2754", "16.7415", "17.1052", "20",
    "20.3571", "20.6531", "25", "26", "30", "30.4762", "36", "36.9285", "39.26", "39.78", "40",
    "46.62", "48", "49", "50", "52", "56", "57", "60", "78", "95", "99", "100", "101", "126",
    "132.3", "252.2", "302.1", "750", "1023", "1964", "2012", "2013", "2019", "2020", "2021",
    "2,231",
)
NUMBER = re.compile(r"(?<![\w.])[-\u2212+]?\d(?:[\d,]*\d)?(?:\.\d+)?")

# Tokens of the lesson's Chapter 3 that are not results to check, each with the reason.
NOT_RESULTS = {
    "7": "the data: the bad point should have read (3, 7)",
    "\u22126": "an entry of the adjugate [[14, -6], [-6, 4]]; the chapter uses Cramer's rule on 6",
    "\u22123.1429": "a negated matrix entry inside a numerator (the product is ledgered)",
    "\u22123.06": "a negated matrix entry inside a numerator (the product is ledgered)",
    "3.14292": "3.1429 squared, its superscript flattened (ledgered as 9.8776)",
    "3.062": "3.06 squared, its superscript flattened (ledgered as 9.3636)",
    "012.4": "table cells x = 0, z = 1, prediction 2.4 run together",
    "132.3": "table cells x = 1, z = 3, prediction 2.3 run together",
    "252.2": "table cells x = 2, z = 5, prediction 2.2 run together",
    "302.1": "table cells x = 3, z = 0, prediction 2.1 run together",
    "2.02": "table cells r = 2.0 and 2.000 run together",
    "10.050": "table cells r = 10.0 and 50.00 run together",
    "11.0000": "table cells x = 1 and w = 1.0000 run together",
    "20.3571": "table cells x = 2 and w = 0.3571 run together",
    "30.4762": "table cells x = 3 and w = 0.4762 run together",
    "1.1001": "table cells 1.100 and 1.848 run together",
    "101": "the denominator 1 + 100 of the spot check (its quotients are ledgered)",
    "49": "7 squared in 1/(1 + 49) (the weight 0.02 is ledgered)",
    "0.35": "the median -0.35 with its sign folded into |r + 0.35|",
    "0.75": "the quantile level of Phi^-1(0.75), a definition",
    "1023": "10^23 with its superscript flattened (ledgered as 10^23)",
    "95": "the efficiency target, a setting",
    "99": "the RANSAC confidence, a setting",
    "1.3": "the lesson's rule of thumb for extra iterations, an input",
    "12": "1e-12 in the lesson's code",
    "-1": "Phi^-1 in a code comment",
    "30": "iters=30 in the lesson's code",
    "0.15": "expected_outlier_rate=0.15 in the lesson's code",
    "0.999": "the confidence argument of findFundamentalMat",
}


def chapter_text():
    lines = SEED.read_text(encoding="utf8").splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Chapter 3: Outliers"))
    end = next(i for i, ln in enumerate(lines) if ln.startswith("Chapter 4: Showcase"))
    return "\n".join(lines[start:end])


def value(token):
    return float(token.replace("\u2212", "-").replace(",", ""))


@pytest.fixture(scope="module")
def ch3(ledgers):
    return {e["key"]: e for e in ledgers["ch3"]["entries"]}


@pytest.mark.skipif(not SEED.exists(), reason="the source lesson is not on this machine")
def test_the_token_list_is_the_lessons():
    assert sorted({m.group(0) for m in NUMBER.finditer(chapter_text())}) == sorted(LESSON_TOKENS)


def test_every_number_the_lesson_prints_is_ledgered(ch3):
    printed = [e["printed_value"] for e in ch3.values() if e["printed_value"] is not None]
    tokens = LESSON_TOKENS
    years = {t for t in tokens if re.fullmatch(r"(19|20)\d\d", t)}
    missing = set()
    for t in set(tokens) - years - set(NOT_RESULTS):
        v = value(t)        # a cell like "2.067-0.050" reads as 0.050: accept either sign
        if not any(math.isclose(abs(v), abs(p), rel_tol=1e-12, abs_tol=1e-15) for p in printed):
            missing.add(t)
    assert not missing, f"lesson numbers with no ledger entry: {sorted(missing, key=value)}"
    assert set(NOT_RESULTS) <= set(tokens), "an exemption names a token the lesson does not print"


def test_worked_example_1_by_exact_arithmetic(ch3):
    x, z = [0, 1, 2, 3], [1, 3, 5, 0]
    n, sx, sxx = 4, sum(x), sum(t * t for t in x)
    sz, sxz = sum(z), sum(a * b for a, b in zip(x, z, strict=True))
    det = n * sxx - sx * sx
    a, b = Fr(sxx * sz - sx * sxz, det), Fr(n * sxz - sx * sz, det)
    assert (a, b) == (Fr(12, 5), Fr(-1, 10))
    assert ch3["ex1_a"]["computed"] == pytest.approx(float(a), abs=1e-14)
    assert ch3["ex1_b"]["computed"] == pytest.approx(float(b), abs=1e-14)
    r = [zi - a - b * xi for xi, zi in zip(x, z, strict=True)]
    assert max(range(4), key=lambda i: abs(r[i])) == 2              # swamping, exactly
    assert ch3["ex1_swamped_index"]["computed"] == 2
    assert abs(r[3]) < abs(r[2])                                    # the outlier is masked
    assert ch3["ex1_outlier_masked"]["computed"] == pytest.approx(float(abs(r[3])), abs=1e-14)


def _wls_exact(w, x=(0, 1, 2, 3), z=(1, 3, 5, 0)):
    A00 = sum(w)
    A01 = sum(wi * xi for wi, xi in zip(w, x, strict=True))
    A11 = sum(wi * xi * xi for wi, xi in zip(w, x, strict=True))
    b0 = sum(wi * zi for wi, zi in zip(w, z, strict=True))
    b1 = sum(wi * xi * zi for wi, xi, zi in zip(w, x, z, strict=True))
    det = A00 * A11 - A01 * A01
    return det, (A11 * b0 - A01 * b1) / det, (A00 * b1 - A01 * b0) / det


def test_worked_example_3_by_exact_arithmetic(ch3):
    """Huber weights min(1, 1/|r|) at r = (-7/5, 7/10, 14/5, -21/10) are 5/7, 1, 5/14, 10/21."""
    w = [Fr(5, 7), Fr(1), Fr(5, 14), Fr(10, 21)]
    det, a, b = _wls_exact(w)
    assert ch3["ex3_det"]["computed"] == pytest.approx(float(det), rel=1e-13)
    assert ch3["ex3_a"]["computed"] == pytest.approx(float(a), rel=1e-13)
    assert ch3["ex3_b"]["computed"] == pytest.approx(float(b), rel=1e-12)
    assert round(float(a), 4) == 2.2518                   # the erratum: not 2.2517
    assert ch3["ex3_a"]["status"] == "erratum"


def test_worked_example_4_by_exact_arithmetic(ch3):
    det, a, b = _wls_exact([Fr(1), Fr(1), Fr(1), Fr(1, 50)])
    assert float(det) == pytest.approx(6.28, abs=1e-12)
    assert ch3["ex4_a"]["computed"] == pytest.approx(float(a), rel=1e-13)
    assert ch3["ex4_b"]["computed"] == pytest.approx(float(b), rel=1e-13)


def test_mad_route_by_hand(ch3):
    r = sorted([-1.4, 0.7, 2.8, -2.1])
    med = (r[1] + r[2]) / 2
    dev = sorted(abs(v - med) for v in r)
    mad = (dev[1] + dev[2]) / 2
    sigma = mad / norm.ppf(0.75)
    assert ch3["mad_median_r"]["computed"] == pytest.approx(med, abs=1e-12)
    assert ch3["mad_mad"]["computed"] == pytest.approx(mad, abs=1e-12)
    assert ch3["mad_sigma"]["computed"] == pytest.approx(sigma, rel=1e-12)
    assert ch3["mad_w_min"]["computed"] == pytest.approx(1.345 * sigma / 2.8, rel=1e-12)


def test_flat_region_and_where_huber_stops(ch3):
    """By hand: signs (-, +, +, -), every |r| >= 1: a triangle with J = (-1 + 3 + 5 - 0) - 2 = 5."""
    got = {(round(ch3[f"flat_v{i}_a"]["computed"], 12), round(ch3[f"flat_v{i}_b"]["computed"], 12))
           for i in range(3)}
    assert got == {(2.0, 0.0), (2.0, round(-1 / 3, 12)), (2.5, -0.5)}
    assert ch3["flat_cost"]["computed"] == 5.0 and ch3["J_huber_truth"]["computed"] == 6.5
    a, b = ch3["ex3_conv_a"]["computed"], ch3["ex3_conv_b"]["computed"]
    r = [1 - a, 3 - a - b, 5 - a - 2 * b, -a - 3 * b]
    assert r[0] <= -1 + 1e-9 and r[1] >= 1 - 1e-9 and r[2] >= 1 - 1e-9 and r[3] <= -1 + 1e-9


def test_tuning_constants_against_the_closed_form_and_the_literature(ch3):
    def huber_eff(k):
        inside = 2 * norm.cdf(k) - 1
        return inside ** 2 / (inside - 2 * k * norm.pdf(k) + 2 * k * k * norm.sf(k))
    root = brentq(lambda k: huber_eff(k) - 0.95, 0.5, 3.0, xtol=1e-13)
    assert ch3["k95_huber"]["computed"] == pytest.approx(root, abs=1e-9)
    assert round(ch3["k95_cauchy"]["computed"], 4) == 2.3849      # Holland and Welsch (1977)
    assert round(ch3["k95_tukey"]["computed"], 3) == 4.685        # Beaton and Tukey (1974)


def test_the_forty_point_conclusion_holds_on_fresh_draws():
    """Other seeds, fewer draws: mid-range outliers are recovered, far-end ones are not."""
    from course.numerics.robust import contaminated_lines
    from irls_lab import irls_batch, line_design
    for where, seed, check in (("mid", 7, lambda p: p > 0.9), ("end", 8, lambda p: p < 0.2)):
        d = contaminated_lines(300, where, seed=seed)
        H = line_design(d.x)
        fit = irls_batch(H, d.Z, "huber", 1.345, iters=5000)
        sd_b = d.sigma / math.sqrt(np.sum((d.x - d.x.mean()) ** 2))     # clean OLS slope sd
        share = float(np.mean(np.abs(fit.theta[:, 1] - 2.0) < 3 * sd_b))
        assert fit.converged.all() and check(share), (where, share)


USAC = r"""
import numpy as np, cv2
cv2.setNumThreads(1)
rng = np.random.default_rng(5)
p1 = rng.uniform(0, 640, (60, 2))
A = np.array([[0.98, -0.17, 12.0], [0.15, 1.02, -7.5]])
p2 = p1 @ A[:, :2].T + A[:, 2] + 0.5 * rng.standard_normal((60, 2))
bad = np.sort(rng.choice(60, 15, replace=False)); p2[bad] = rng.uniform(0, 640, (15, 2))
M, inl = cv2.estimateAffine2D(p1, p2, method=cv2.USAC_MAGSAC, ransacReprojThreshold=1.5,
                              confidence=0.999)
print(repr(M.tolist()), inl.ravel().tolist())
"""


def test_opencv_usac_is_repeatable_between_processes():
    """The chapter's consensus numbers are only ledger-worthy if two runs agree exactly."""
    runs = [subprocess.run([sys.executable, "-c", USAC], capture_output=True, text=True,
                           check=True).stdout for _ in range(2)]
    assert runs[0] == runs[1] and runs[0].strip()


def test_the_errata_are_the_ones_the_chapter_explains(ch3):
    errata = {k for k, e in ch3.items() if e["status"] == "erratum"}
    expected = {"ex3_ad", "ex3_det", "ex3_n1", "ex3_anum", "ex3_a", "start_matters",
                "tab_huber1_a", "tab_huber1_b", "init_vs_kernel"}
    expected |= {"ex1_masking_words"}             # the lesson's masking is swamping
    expected |= {"fm1_fix_words"}                 # Huber after consensus is not the fix
    expected |= {"blk_words"}                     # Ceres has no noise model; the block's norm
    assert errata == expected


# Statements of Chapter 3's prose that a number decides: each must be a ledger claim that holds
# (dropping one from the chapter, or turning it back into a bare record, fails here).
CLAIMS = ["ex1_inverted", "ex1_swamped_index", "ex1_drop_worse", "huber_join_gap",
          "ex2_huber_same_as_at_1", "ex2_cauchy_below_half", "ex3_still_wrong", "mad_w_min",
          "mad_fit_wmin", "tab_recovered_count", "lev_hides", "sm_matched_gap", "sp_agree",
          "sp_agree_raw", "cv_fp", "cv_refit_gap", "fm1_broken_flag", "fm1_fixed_ok", "barron_gap",
          "dcs_gap", "forty_claim_mid", "forty_fails_end", "exA_one_cost", "exA_many_lines",
          "exB_smaller", "exD_w3_zero", "exD_exact"]
CLAIMS += ["ex1_outlier_masked"]                                    # masking, in its usual sense
CLAIMS += ["fm1_huber_cons_err", "fm1_cauchy_ols_err", "fm1_mad_at_cons",
           "fm1_inlier_r_max"]                                      # failure mode 1's fix
CLAIMS += ["blk_eff2_below"]                                        # Huber on a 2-D block
CLAIMS += ["exA_on_boundary", "exA_never_inside", "mad_break_45_ratio"]  # the Low items
CLAIMS += ["mm_monotone", "mm_majorises"]                           # IRLS as MM


@pytest.mark.parametrize("key", CLAIMS)
def test_the_prose_claims_are_ledger_claims_that_hold(ch3, key):
    e = ch3[key]
    assert e["claim_op"] is not None, f"{key} is a record, not a claim"
    assert e["status"] == "holds", (key, e["status"], e["note"])
