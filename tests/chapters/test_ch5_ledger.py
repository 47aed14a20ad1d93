"""Chapter 5's ledger against the lesson's text and against arithmetic done here.

The generic ledger tests (tests/book) re-derive each verdict from its numbers.
These check what is particular to Chapter 5: that the lesson's printed numbers
of the field guide are on the books (read from the lesson when it is at hand),
that the worked examples agree with exact rational arithmetic and closed forms
written out here, that the errata are the expected ones with reasons, and that
the chapter's claims carry the numbers that decide them.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction as Fr

import pytest
from scipy.stats import chi2, norm

from course.paths import ROOT

CH = "ch5"
SEED = next((d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt" for d in ROOT.parents
             if (d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt").exists()),
            ROOT.parent / "shared" / "seed" / "000_addc9ce4a4578cfb.txt")

# The lesson's printed numbers that the field guide must ledger: key -> as printed.
PRINTED = {
    "open_nis": "400", "cs_r95_2": "2.448", "cs_mad_k": "1.4826", "cs_ws": "0.0625",
    "cs_logq": "\u22120.02803", "cs_k_raw": "71.4", "cs_k": "72",
    "a_ln005": "2.9957", "a_c95": "5.9915", "a_r95": "2.4477", "a_c196": "3.8416",
    "a_half196": "1.9208", "a_tail196": "0.1465", "a_mass196": "0.854", "a_mass196_pc": "85.4",
    "b_sag_mm": "0.125", "b_sag_ratio": "0.25",
    "d_x": "3.2", "d_P": "0.20", "d_sigma": "0.447", "d_K": "0.8", "d_avg": "2.0",
    "d_avg_var": "0.3125", "d_avg_sigma": "0.559", "d_gain_pc": "20",
    "we5_d2": "2.50", "we5_sqrt": "1.58", "we5_d2_push": "9.25",
    "we6_meas_info": "400", "we6_weak_info": "0.01", "we6_tight_info": "400",
    "we7_s": "0.2224", "we7_delta": "0.2991", "we7_w_out": "0.0997", "we7_ss": "7.2750",
    "we7_var": "1.8188", "we7_sd": "1.3486", "we7_delta_bug": "1.8139", "we7_w_bug": "0.605",
    "we8_cos": "0.87758", "we8_sin": "0.47943", "we8_t_range": "3.081e-4",
    "we8_t_bear": "5.746e-4", "we8_S00": "8.827e-4", "we8_S01": "\u22128.835e-4",
    "we8_S11": "2.0173e-3", "we8_trace": "2.900e-3", "we8_det": "1.00e-6", "we8_det_a": "1.781e-6",
    "we8_det_b": "7.806e-7", "we8_mc_se": "1.0", "we8_rel_mean": "1.5", "we8_bias_60m": "0.75",
    "we8_bias_ratio_2deg": "1.75", "we9_sd": "0.20", "we9_z": "2,000",
    "A_wire": "28.8", "A_P_bytes": "1,800", "B_P_MB": "18.4", "B_schur": "125",
    "D_gate6": "12.592", "cm_sigma_points": "31",
}
# the dimension table, cell by cell
for m, cells in {1: ("3.841", "1.960", "9.000", "3.000"), 2: ("5.991", "2.448", "11.829", "3.439"),
                 3: ("7.815", "2.796", "14.156", "3.762"),
                 6: ("12.592", "3.549", "20.062", "4.479")}.items():
    PRINTED.update(dict(zip((f"dim{m}_c95", f"dim{m}_r95", f"dim{m}_c3", f"dim{m}_r3"), cells,
                            strict=True)))

# The lesson's numbers this chapter finds wrong, or whose claims fail; each must carry a reason.
ERRATA = {"dim3_r95", "dim6_r95", "we8_det_b", "we8_rel_mean", "dbg1_q_not_white",
          "we8_range_free_rule",
          "dbg1_rho_inflates", "lesson_mad_survives", "lesson_quote_nine_words",
          # the numbers drill's rows, judged by the drills bank (the Drills page carries the same)
          "drill_flops_1515", "drill_nis_window_sd__2"}


@pytest.fixture(scope="module")
def ch5(ledgers):
    if CH not in ledgers:
        pytest.fail("no Chapter 5 ledger in _build/ledger: run `make book`")
    return {e["key"]: e for e in ledgers[CH]["entries"]}


def value(ch5, key):
    return ch5[key]["computed"]


def _lesson_chapter5():
    text = SEED.read_text(encoding="utf-8")
    start = text.index("Chapter 5: The Field Guide\n\nHere is")
    return text[start:]


def test_the_printed_numbers_are_the_lessons():
    """The table above is the lesson's: every printed value occurs in its Chapter 5 text."""
    if not SEED.exists():
        pytest.skip("the lesson is not beside the repository")
    lesson = _lesson_chapter5().replace("\u2212", "-").replace("×10", "e").replace("\u2009", "")
    lesson = re.sub(r"e([-−]?)(\d)", r"e\1\2", lesson)
    for key, printed in PRINTED.items():
        token = printed.replace("\u2212", "-")
        if "e" in token:                       # 2.900×10−3 is rendered 2.900e-3 above
            mant, exp = token.split("e")
            assert mant in lesson and exp.lstrip("-") in lesson, key
        else:
            assert token in lesson, (key, token)


def test_every_printed_number_is_ledgered_with_the_lessons_text(ch5):
    for key, printed in PRINTED.items():
        assert key in ch5, key
        assert ch5[key]["printed"] == printed, key


def test_the_errata_are_the_expected_ones_with_reasons(ch5):
    found = {k for k, e in ch5.items() if e["status"] == "erratum"}
    assert found == ERRATA
    for k in ERRATA:
        assert len(ch5[k]["note"] or "") > 40, k


def test_no_entry_disagrees(ch5):
    assert not [k for k, e in ch5.items() if e["status"] == "DISAGREES"]


def test_the_2d_numbers_by_closed_form(ch5):
    assert value(ch5, "a_c95") == pytest.approx(-2 * math.log(0.05), rel=1e-13)
    assert value(ch5, "a_mass196") == pytest.approx(1 - math.exp(-1.96 ** 2 / 2), rel=1e-13)
    assert round(1 / math.exp(-1.96 ** 2 / 2)) == 7                    # "one pass in seven"
    for m in (1, 2, 3, 6):
        assert value(ch5, f"dim{m}_c95") == pytest.approx(chi2.isf(0.05, m), rel=1e-10)
        assert value(ch5, f"dim{m}_r3") == pytest.approx(math.sqrt(chi2.isf(0.0027, m)), rel=1e-10)
    # the lesson's 2.796 and 3.549 are the roots of the quantiles rounded to three decimals
    assert round(math.sqrt(round(chi2.isf(0.05, 3), 3)), 3) == 2.796
    assert round(math.sqrt(chi2.isf(0.05, 3)), 3) == 2.795


def test_worked_example_1_in_fractions(ch5):
    P, R, z = Fr(1), Fr(1, 4), Fr(4)
    post = 1 / (1 / R + 1 / P)
    assert post == Fr(1, 5) and post * (z / R) == Fr(16, 5)
    K = P / (P + R)
    assert K * z == Fr(16, 5) and (1 - K) * P == Fr(1, 5)
    assert value(ch5, "d_x") == pytest.approx(3.2, rel=1e-14)
    assert value(ch5, "d_P") == pytest.approx(0.2, rel=1e-14)
    # fused over averaged sigma: sqrt(1/5) / sqrt(5/16) = sqrt(16/25) = 4/5 exactly
    assert (Fr(1, 5) / Fr(5, 16)) == Fr(16, 25)
    assert value(ch5, "d_gain_pc") == pytest.approx(20.0, rel=1e-12)


def test_worked_example_5_in_fractions(ch5):
    d2 = (Fr(30, 100) / Fr(2, 10)) ** 2 + (Fr(5, 100) / Fr(1, 10)) ** 2
    assert d2 == Fr(5, 2)
    assert value(ch5, "we5_d2") == pytest.approx(2.5, rel=1e-14)
    d2p = (Fr(60, 100) / Fr(2, 10)) ** 2 + (Fr(5, 100) / Fr(1, 10)) ** 2
    assert value(ch5, "we5_d2_push") == pytest.approx(float(d2p), rel=1e-14)


def test_worked_example_6_is_the_square_of_a_sigma_ratio(ch5):
    assert value(ch5, "we6_meas_info") == pytest.approx(4 / 0.1 ** 2)
    assert value(ch5, "we6_tight_info") == pytest.approx(1 / 0.05 ** 2)
    assert value(ch5, "we6_worth_four") == pytest.approx(4.0)


def test_worked_example_7_in_fractions(ch5):
    r = [Fr(10, 100), Fr(-20, 100), Fr(15, 100), Fr(-5, 100), Fr(300, 100)]
    srt = sorted(r)
    med = srt[2]
    mad = sorted(abs(x - med) for x in r)[2]
    assert (med, mad) == (Fr(1, 10), Fr(15, 100))
    s = 1.4826 * float(mad)                      # the lesson's rounded constant: close, not equal
    assert value(ch5, "we7_s") == pytest.approx(float(mad) / norm.ppf(0.75), rel=1e-12)
    assert value(ch5, "we7_s") == pytest.approx(s, rel=1e-4)
    s_exact = float(mad) / norm.ppf(0.75)
    assert value(ch5, "we7_w_out") == pytest.approx(1.345 * s_exact / 3, rel=1e-12)
    mean = sum(r) / 5
    ss = sum((x - mean) ** 2 for x in r)
    assert ss == Fr(291, 40)                     # 7.2750
    assert value(ch5, "we7_var") == pytest.approx(float(ss / 4), rel=1e-13)
    assert value(ch5, "we7_w_bug") == pytest.approx(1.345 * math.sqrt(float(ss / 4)) / 3, rel=1e-12)


def test_worked_example_8_by_rotation_invariants(ch5):
    sr, st, rr, th = 0.02, 0.005, 10.0, 0.5
    c, s = math.cos(th), math.sin(th)
    S00 = c * c * sr ** 2 + (rr * s) ** 2 * st ** 2
    S01 = c * s * sr ** 2 - rr * rr * s * c * st ** 2
    assert value(ch5, "we8_S00") == pytest.approx(S00, rel=1e-12)
    assert value(ch5, "we8_S01") == pytest.approx(S01, rel=1e-12)
    assert value(ch5, "we8_trace") == pytest.approx(sr ** 2 + (rr * st) ** 2, rel=1e-12)
    assert value(ch5, "we8_det") == pytest.approx((sr * rr * st) ** 2, rel=1e-9)
    # the erratum's reason: the lesson squared the rounded entry
    assert round((8.835e-4) ** 2, 10) == pytest.approx(7.806e-7, abs=5e-11)
    assert round(S01 ** 2 * 1e7, 3) == 7.807


def test_worked_example_9_and_the_window(ch5):
    assert value(ch5, "we9_nis") == pytest.approx((0.40 / 0.02) ** 2, rel=1e-12)
    assert value(ch5, "we9_z") == pytest.approx(399 / math.sqrt(2 / 50), rel=1e-12)
    lo, hi = chi2.ppf([0.025, 0.975], 50) / 50
    assert value(ch5, "open_band_lo") == pytest.approx(lo, rel=1e-9)
    assert value(ch5, "open_band_hi") == pytest.approx(hi, rel=1e-9)


def test_the_design_prompts_numbers_by_hand(ch5):
    assert value(ch5, "A_wire") == pytest.approx(2 * 6 * 6 * 8 * 50 / 1e3)
    assert value(ch5, "A_wire_tri") == pytest.approx(2 * 21 * 8 * 50 / 1e3)
    assert value(ch5, "B_P_MB") == pytest.approx(1515 ** 2 * 8 / 1e6)
    assert value(ch5, "B_schur") == pytest.approx((750 / 150) ** 3)
    assert value(ch5, "D_p3p_20") == math.ceil(math.log(0.01) / math.log(1 - 0.2 ** 3))
    assert value(ch5, "D_d2_wrong") == pytest.approx(9.0)
    assert value(ch5, "D_drift_max") == pytest.approx(3.0 / math.sqrt(chi2.ppf(0.95, 6)))
    # one window's detection power for a 2x sigma lie, m = 3, N = 50, by SciPy directly
    hi = chi2.ppf(0.975, 150) / 50
    assert value(ch5, "C_detect_20") == pytest.approx(100 * chi2.sf(hi * 50 / 4, 150), rel=1e-9)
    # the planner's 95 % margin on a reported 2 cm against a true 40 cm: mass outside
    k = math.sqrt(-2 * math.log(0.05)) * 0.02 / 0.40
    assert value(ch5, "A_outside_pc") == pytest.approx(100 * math.exp(-k * k / 2), rel=1e-9)


def test_the_decision_tree_table_is_the_models(ch5):
    from course.sims import decision_tree as dt
    assert value(ch5, "tree_leaves") == len(dt.leaves()) == 12
    assert value(ch5, "ex4_map_leaves") == 6


def test_the_claims_carry_the_numbers_that_decide_them(ch5):
    claims = {k: e for k, e in ch5.items() if e.get("claim") or e["status"] == "holds"}
    for key in ("a_one_in_seven", "d_gain_exact", "we6_worth_is_four", "we8_sampling_dominated",
                "we5_flip", "A_margin_useless", "D_gate_admits", "dbg1_sign_separates",
                "tree_refit_beats_huber", "tree_refit_beats_start"):
        assert key in claims and claims[key]["status"] == "holds", key


def test_the_chapters_drill_rows_are_the_drills_pages(ch5, ledgers):
    """The numbers drill's entries here equal the Drills page's, value for value and verdict."""
    if "drills" not in ledgers:
        pytest.skip("the Drills page ledger is not built")
    dr = {e["key"]: e for e in ledgers["drills"]["entries"]}
    ours = {k: e for k, e in ch5.items() if k.startswith("drill_")}
    assert len(ours) >= 30, sorted(ours)
    for key, e in ours.items():
        other = dr[key[len("drill_"):]]
        assert e["printed"] == other["printed"], key
        assert e["computed"] == pytest.approx(other["computed"], rel=1e-12, abs=1e-15), key
        assert e["status"] == other["status"], key


def test_the_execution_time_is_measured(ch5):
    assert ch5["exec_s"]["status"] == "measured" and ch5["exec_s"]["computed"] > 0


# -- every number the lesson prints in Chapter 5 is in the ledger ------------------------------

# The number tokens of Chapters 3 and 4, plus one form this chapter uses: a mantissa with its power
# of ten, "8.827\u00d710\u22124" (the superscript flattened into "10\u22124"), read as one number.
NUMBER = re.compile(r"(?<![\w.])[-\u2212+]?\d(?:[\d,]*\d)?(?:\.\d+)?"
                    r"(?:\s?\u00d7\s?10[-\u2212]?\d+)?")
# Every distinct number token of the lesson's "Chapter 5: The Field Guide" (from its heading to the
# end of the lesson), read once from the lesson's text (which is not part of the repository) and
# re-read when the lesson is at hand.
LESSON_TOKENS = (
    "0", "0,1", "0.005", "0.0052", "0.01", "0.02", "0.022", "0.04", "0.05", "0.052", "0.0625",
    "0.0997", "0.1", "0.10", "0.12", "0.125", "0.1465", "0.15", "0.2", "0.20", "0.2025", "0.2224",
    "0.25", "0.2500", "0.283", "0.29", "0.2991", "0.3", "0.30", "0.3125", "0.40", "0.4225",
    "0.447", "0.4794", "0.47943", "0.5", "0.52", "0.54", "0.559", "0.6", "0.60", "0.605", "0.6400",
    "0.6745", "0.75", "0.8", "0.85", "0.854", "0.87758", "0.8776", "0.87762", "0.9", "0.9375",
    "0.95", "0.99", "1", "1,515", "1,5153", "1,800", "1.0", "1.000", "1.00\u00d710\u22126",
    "1.2 \u00d7 10\u22127", "1.25\u00d710\u22125", "1.3", "1.345", "1.3486", "1.4826", "1.5",
    "1.51", "1.52", "1.58", "1.75", "1.781\u00d710\u22126", "1.8139", "1.8188", "1.9208", "1.96",
    "1.962", "10", "10.0", "100", "1012", "104", "108", "11", "12", "12.59", "12.592", "125", "13",
    "13.8411", "15", "1503", "16", "17", "18.4", "1805", "1809", "1936", "1960", "1964", "1966",
    "1981", "1993", "1997", "2", "2,000", "2,2", "2,20000", "2,300", "2.0",
    "2.0173\u00d710\u22123", "2.2 \u00d7 10\u221216", "2.25", "2.40", "2.4477", "2.448", "2.45",
    "2.50", "2.5\u00d710\u22123", "2.5\u00d710\u22125", "2.90", "2.900\u00d710\u22123", "2.9957",
    "20", "20,000", "200", "20000", "2001", "2004", "2009", "2012", "2017", "2019", "202", "2020",
    "2021", "2022", "2024", "225", "25", "25.9912", "28.6", "28.8", "3", "3.0", "3.00",
    "3.081\u00d710\u22124", "3.2", "3.5 \u00d7 109", "3.55", "3.8416", "30", "300", "31", "35",
    "36", "37.8152", "4", "4 \u00d7 102", "4 \u00d7 109", "4.0\u00d710\u22124", "4.79432", "40",
    "40,000", "400", "4\u00d710\u22124", "5", "5.746\u00d710\u22124", "5.7600", "5.991", "5.9915",
    "50", "500", "5152", "53", "576", "6", "6,2", "60", "612.5923", "7", "7.2750",
    "7.806\u00d710\u22127", "70", "71.4", "72", "7503", "8", "8.7758", "8.827\u00d710\u22124",
    "8.835\u00d710\u22124", "85.4", "9", "9.00", "9.25", "95", "99", "99.73", "\u22120.02803",
    "\u22120.05", "\u22120.20", "\u22120.45", "\u22120.50", "\u22120.65", "\u22120.80", "\u22122",
    "\u22124.7943", "\u22128.835\u00d710\u22124",
)

# Years: of the works the cheat sheet and the reading list cite (Legendre 1805, Gauss 1809, ...).
YEAR = re.compile(r"(18|19|20)\d\d")
# Tokens made by the text extraction running adjacent table cells together (each cell is
# ledgered on its own).
RUN_TOGETHER = {
    "13.8411": "dimension table: m = 1 run into its 95 % quantile 3.841 (dim1_c95)",
    "25.9912": "dimension table: m = 2 run into 5.991 (dim2_c95)",
    "37.8152": "dimension table: m = 3 run into 7.815 (dim3_c95)",
    "612.5923": "dimension table: m = 6 run into 12.592 (dim6_c95)",
    "1.51": "numbers drill: the answer 1.5 run into its arithmetic '1/\u03a6\u207b\u00b9(0.75)' "
            "(drill_mad_factor)",
}
# Powers whose superscript the text lost: '0.022' is 0.02\u00b2.  The power itself is ledgered under
# the key named, or the base is an input.
FLATTENED = {
    "0.022": "0.02\u00b2 = 4.0\u00d710\u207b\u2074, the range variance (we8_Sx_r)",
    "0.0052": "0.005\u00b2 = 2.5\u00d710\u207b\u2075, the bearing variance (we8_Sx_t)",
    "0.052": "0.05\u00b2 = 2.5\u00d710\u207b\u00b3, the cross-beam variance (we8_cross_sq)",
    "0.87762": "0.8776\u00b2 in the range term of \u03a3y[0,0] (we8_t_range)",
    "4.79432": "4.7943\u00b2 in the bearing term of \u03a3y[0,0] (we8_t_bear)",
    "0.12": "0.1\u00b2 = 0.01, the weak prior's share (we6_weak_info)",
    "202": "20\u00b2 = 400, the tight prior's share and the NIS of a 20\u00d7 lie (we6_tight_info)",
    "0.52": "0.5\u00b2 = 0.25 (we5_u1sq)",
    "1.52": "1.5\u00b2 = 2.25 (we5_u0sq)",
    "1.962": "1.96\u00b2 = 3.8416 (a_c196)",
    "0.54": "0.5\u2074 = w^s = 0.0625 (cs_ws)",
    "53": "5\u00b3 = 125, the Schur speed-up (B_schur)",
    "7503": "750\u00b3 over 150\u00b3, the Schur speed-up (B_schur)",
    "1503": "750\u00b3 over 150\u00b3, the Schur speed-up (B_schur)",
    "5152": "1,515\u00b2 \u00d7 8 B = 18.4 MB, its '1,' cut off (drill_bytes_slam__1)",
    "1,5153": "1,515\u00b3 = 3.5\u00d710\u2079 (B_n3)",
    "104": "\u03ba(H) = 10\u2074, the drill's input",
    "108": "\u03ba\u00b2 = 10\u2078: eight digits lost (we6_kappa2_digits)",
    "1012": "eigenvalues 'around 10\u00b9\u00b2': the size of a symptom, not a result",
}
NOT_RESULTS = {
    # inputs the lesson states
    "0.40": "the observed 40 cm error, an input of the opening and of worked example 9",
    "40": "the same 40 cm",
    "17": "a 17\u00b0 bearing, an input (we8_bias_ratio_17deg is its result)",
    "0.95": "a confidence level, a setting",
    "0.99": "a confidence level, a setting",
    "95": "the 95 % level, a setting",
    "99.73": "the 3\u03c3 level of the dimension table, a setting",
    "0.02": "the reported 2 cm, and the lidar's range sigma: inputs",
    "0.005": "the bearing sigma, 5 mrad: an input",
    "0.04": "an entry of worked example 5's S, (20 cm)\u00b2: the drill's data",
    "50": "50 Hz, N = 50 and 50 % inliers: inputs",
    "60": "the 60 m range of the bias example, an input",
    "200": "200 landmarks, an input",
    "300": "N = 300 innovations, an input",
    "500": "500 landmarks, an input",
    "0.9": "the top of the lesson's '0.6\u20130.9' autocorrelation band, a threshold it states",
    "99": "'one block owning 99 % of the cost', a threshold it states",
    # labels and code
    "7": "a section number (section 7)",
    "11": "the subscript of \u03a3y,11",
    "12": "1e-12, the floor in the lesson's IRLS code",
    "0,1": "the interval [0,1] of the weights, in a code comment",
    "2,2": "an array shape in a code comment",
    "6,2": "an array shape in a code comment",
    "2,300": "an array shape in a code comment",
    "2,20000": "an array shape in a code comment",
}


def chapter5_text():
    lines = SEED.read_text(encoding="utf8").splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Chapter 5: The Field"))
    return "\n".join(lines[start:])


def token_value(token):
    """'1,515' -> 1515.0; '8.827\u00d710\u22124' -> 8.827e-4; '4 \u00d7 109' -> 4e9."""
    t = token.replace("\u2212", "-").replace(",", "").replace(" ", "")
    if "\u00d7" in t:
        mant, power = t.split("\u00d7")
        return float(mant) * 10.0 ** int(power[2:])
    return float(t)


def test_token_value_reads_the_lessons_notation():
    assert token_value("8.827\u00d710\u22124") == pytest.approx(8.827e-4, rel=1e-15)
    assert token_value("4 \u00d7 109") == pytest.approx(4e9, rel=1e-15)
    assert token_value("\u22121,000") == -1000.0


@pytest.mark.skipif(not SEED.exists(), reason="the source lesson is not on this machine")
def test_the_token_list_is_the_lessons():
    assert sorted({m.group(0) for m in NUMBER.finditer(chapter5_text())}) == sorted(LESSON_TOKENS)


def test_the_exemptions_name_tokens_the_lesson_prints():
    exempt = set(RUN_TOGETHER) | set(FLATTENED) | set(NOT_RESULTS)
    assert exempt <= set(LESSON_TOKENS), sorted(exempt - set(LESSON_TOKENS))
    assert not set(RUN_TOGETHER) & set(FLATTENED) and not set(FLATTENED) & set(NOT_RESULTS)


def test_every_number_the_lesson_prints_is_ledgered(ch5):
    """A token counts as ledgered when some entry's printed value is it; a per-cent entry also
    covers the same number as a fraction, and the reverse."""
    printed = [(e["printed_value"], e["unit"]) for e in ch5.values()
               if e["printed_value"] is not None]
    exempt = set(RUN_TOGETHER) | set(FLATTENED) | set(NOT_RESULTS)
    missing = set()
    for t in set(LESSON_TOKENS) - exempt:
        if YEAR.fullmatch(t):
            continue
        v = abs(token_value(t))
        if not any(math.isclose(v * f, abs(p), rel_tol=1e-12, abs_tol=1e-15)
                   for p, unit in printed for f in ((1.0, 0.01, 100.0) if unit == "%" else (1.0,))):
            missing.add(t)
    assert not missing, f"lesson numbers with no ledger entry: {sorted(missing, key=token_value)}"


def test_no_exempt_token_is_ledgered_after_all(ch5):
    """An exemption is for a number that is not a result: one the ledger prints is not exempt."""
    printed = {e["printed_value"] for e in ch5.values() if e["printed_value"] is not None}
    numbers = {t for t in FLATTENED | NOT_RESULTS if re.fullmatch(r"[^,]*|\d{1,3}(,\d{3})+", t)}
    wrongly = {t for t in numbers if token_value(t) in printed}
    assert not wrongly, sorted(wrongly)
