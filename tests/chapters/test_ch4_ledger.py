"""Chapter 4's ledger: every table cell is on the books, and the constructions the chapter
infers are checked here by independent arithmetic.

The generic ledger tests (tests/book) re-derive each verdict from its numbers.
These tests check what is particular to Chapter 4: that the lesson's tables are
ledgered cell by cell, that the reasons the errata give are true (the exact
abscissae, the far-end construction, the 40-sweep cap), and that the drills
shown in the chapter are the drills bank's numbers.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import irls_lab as il
from course.paths import ROOT

CH = "ch4"


@pytest.fixture(scope="module")
def ch4(ledgers):
    if CH not in ledgers:
        pytest.fail("no Chapter 4 ledger in _build/ledger: run `make book`")
    return {e["key"]: e for e in ledgers[CH]["entries"]}


TABLES = {
    "the drag table": [f"drag{i}_{c}" for i in range(12) for c in ("r_l2", "l2", "h", "r_c", "c")],
    "the two-basin table": [f"bt{t}_{c}" for t in ("02", "03", "04", "05", "06", "1")
                            for c in ("warm_a", "warm_b", "warm_J", "cold_a", "cold_b", "cold_J",
                                      "ratio")],
    "the basin-gap table": [f"fm2_{t}_{c}" for t in ("1", "07", "06", "05", "04", "03", "02")
                            for c in ("Ja", "Jb", "gap", "ds")],
    "the far-end table": [f"far_{n}_{c}" for n in ("l2", "huber", "cauchy")
                          for c in ("a", "b", "sa", "sb", "ratio", "err")],
    "the identity table": [f"id_{t}_{c}" for t in ("mid", "far")
                           for c in ("sxpsi", "spsi", "xbar", "xk", "lev", "sb", "sa", "ratio")],
    "the default-state table": [f"def_{n}_{c}" for n in ("l2", "huber", "cauchy")
                                for c in ("a", "b", "rk", "psi", "sum", "share")],
    "the per-inlier Cauchy table": [f"ct{i}_{c}" for i in range(14) for c in ("r", "w", "psi")],
    "the sweep trace": [f"tr{s}_{c}" for s in ("m1", "0", "1", "2", "5", "7")
                        for c in ("a", "b", "w", "det")],
    "Experiment 5's dataset table": [f"e5_{c}{t}" for t in ("10", "0583", "0471", "035", "020")
                                     for c in ("w", "n")],
    "the 400-draw table": [f"ens400_{c}{t}" for t in ("inf", "10", "0583", "0471", "035", "020")
                           for c in ("w", "sd", "var", "eff")],
    "the 4,000-draw table": [f"ens4000_{c}" for t in ("0583", "0471", "035", "030", "025", "020")
                             for c in (f"m{t}", f"sd{t}", f"p1_{t}", f"p5_{t}", f"p20_{t}")],
    "the RANSAC table": [f"rs{w}_{c}" for w in ("90", "80", "50", "30", "20")
                         for c in ("n2", "n3", "proj", "vs")],
    "the frozen offset by hand": ["fo_s11", "fo_s12", "fo_s22", "fo_13s22", "fo_s12sq", "fo_det",
                                  "fo_xk", "fo_num_a", "fo_num_b", "fo_g_a", "fo_g_b", "fo_da",
                                  "fo_db", "fo_in_a", "fo_in_b", "fo_hub_a", "fo_hub_b",
                                  "fo_diff_a", "fo_diff_b", "fo_half", "fo_double"],
    "the Cauchy check by hand": ["cj_rk2", "cj_den", "cj_psik", "cj_mean_r", "cj_mean_r2",
                                 "cj_psi_of_mean", "cj_mean_of_psi", "cj_lower", "cj_inl_sum",
                                 "cj_total", "cj_share", "cj_short_total", "cj_short_share"],
}


@pytest.mark.book
@pytest.mark.parametrize("table", sorted(TABLES))
def test_every_cell_of_the_lessons_tables_is_ledgered(ch4, table):
    missing = [k for k in TABLES[table] if k not in ch4]
    assert not missing, f"{table}: not in the ledger: {missing}"
    unprinted = [k for k in TABLES[table] if ch4[k]["printed"] is None
                 and ch4[k]["status"] not in ("new", "measured")]
    assert not unprinted


@pytest.mark.book
def test_the_lessons_claims_carry_the_number_that_decides_them(ch4):
    """Each claim is an entry; the refuted ones are errata whose reason is stated."""
    for key in ("l2_lock_dev", "huber_same_fit", "huber_lock_dev", "sensible_gap_max", "bt10_same",
                "id_dev", "fo_match", "fo_linear_dev"):
        assert ch4[key]["computed"] < 1e-8, key           # 'exactly', 'identical', 'the arms agree'
    assert ch4["lev_ratio"]["status"] == "agrees"                           # '23x'
    assert ch4["n_minima"]["computed"] >= 3                          # 'at least three basins'
    refuted = ["fo_half_ratio", "c_tail_relerr", "gap_peak_claim", "window_min_lesson",
               "far_ratio_min", "bad_r_others_max"]
    refuted += ["sw0_masking_words"]
    refuted += ["big14_lesson_no"]
    refuted += ["far_huber_lesson"]
    for key in refuted:
        e = ch4[key]
        assert e["status"] == "erratum" and e["claim"] and len(e["note"]) > 20, key


# ------------------------------------------------ the reasons the errata give
def _frozen_offset(x, y, k=6, delta=1.0):
    """-delta G^-1 (1, x_k) by numpy.linalg.solve, G the inliers' normal matrix."""
    m = np.arange(x.size) != k
    A = np.column_stack([np.ones(m.sum()), x[m]])
    return -delta * np.linalg.solve(A.T @ A, np.array([1.0, x[k]]))


@pytest.mark.book
def test_the_exact_abscissae_reproduce_the_lessons_frozen_offset(ch4, printed):
    x, y = il.bench_points()
    exact = 10.0 * np.arange(14) / 13.0
    p = printed[CH]
    for key, j in (("fo_da", 0), ("fo_db", 1)):
        assert abs(_frozen_offset(exact, y)[j] - p[key]) <= 5e-7          # six printed decimals
        assert abs(_frozen_offset(x, y)[j] - p[key]) > 5e-7               # the published x do not
        assert ch4[key]["status"] == "exact abscissae" and "exact abscissae" in ch4[key]["note"]
        assert abs(ch4[key]["alt_value"] - p[key]) <= 5e-7


@pytest.mark.book
def test_the_far_end_dataset_is_the_clean_points_with_point_13_lowered_by_15(printed):
    """np.polyfit on the inferred construction gives the lesson's L2 line; a pull of 13 does not."""
    x, y = il.bench_points(clean=True)
    p = printed[CH]
    for pull, ok in ((15.0, True), (13.0, False)):
        z = y.copy()
        z[13] -= pull
        b, a = np.polyfit(x, z, 1)
        match = bool(abs(a - p["far_l2_a"]) <= 5e-4 and abs(b - p["far_l2_b"]) <= 5e-4)
        assert match is ok, pull
        cold = (z[13] - z[12]) / (x[13] - x[12])
        assert bool(abs(cold - p["far_cold_b"]) <= 5e-3) is ok, pull


@pytest.mark.book
def test_the_lessons_boundary_is_the_40_sweep_cap(ch4, printed):
    assert ch4["bnd_cap40"]["status"] == "agrees"
    assert ch4["bnd_start"]["status"] == "erratum" and "40" in ch4["bnd_start"]["note"]
    assert abs(ch4["bnd_fold"]["computed"] - printed[CH]["bnd_start"]) > 5e-3
    caps = [ch4[f"bnd_cap{c}"]["computed"] for c in (20, 30)] + [ch4["bnd_cap40"]["computed"]] + [
        ch4[f"bnd_cap{c}"]["computed"] for c in (50, 100, 200)]
    assert all(a >= b - 1e-5 for a, b in zip(caps, caps[1:], strict=False))   # more sweeps: lower
    assert caps[-1] - ch4["bnd_fold"]["computed"] < 5e-4


@pytest.mark.book
def test_the_tail_constant_is_the_inliers_own_cauchy_fit(ch4):
    """Independent: SciPy's Cauchy fit of the thirteen inliers gives the limiting sum of |psi|."""
    from oracles import robust_fit
    x, y = il.bench_points()
    m = np.arange(14) != 6
    res = robust_fit(np.column_stack([np.ones(m.sum()), x[m]]), y[m], "cauchy", 1.0, [1.0, 2.0])
    r = y[m] - res.x[0] - res.x[1] * x[m]
    S = np.sum(np.abs(r / (1 + r * r)))
    assert ch4["c_tail_S"]["computed"] == pytest.approx(S, rel=1e-6)
    assert ch4["c_tail_S"]["status"] == "erratum"


# --------------------------------------------------------------- the drills
@pytest.mark.book
def test_the_chapters_drills_are_the_drills_banks_numbers(ledgers):
    """The chapter renders the bank; its drill entries equal the Drills page's, value for value."""
    if "drills" not in ledgers:
        pytest.skip("the Drills page ledger is not built")
    ch = {e["key"]: e for e in ledgers[CH]["entries"] if e["key"].startswith("drill_")}
    dr = {e["key"]: e for e in ledgers["drills"]["entries"]}
    assert ch, "no drill entries in Chapter 4's ledger"
    for key, e in ch.items():
        if key == "drill_rows":
            continue
        other = dr[key[len("drill_"):]]
        assert e["printed"] == other["printed"], key
        assert e["computed"] == pytest.approx(other["computed"], rel=1e-9, abs=1e-12), key
        assert e["status"] == other["status"], key


@pytest.mark.book
def test_the_execution_time_is_measured(ch4):
    assert ch4["exec_seconds"]["status"] == "measured" and ch4["exec_seconds"]["computed"] > 0


@pytest.mark.book
def test_the_conditions_the_prose_states_still_hold(ch4):
    """Sentences whose words depend on a computed value ('one good point', 'nothing happens',
    'between the detents') are checked here, so the prose cannot drift from the numbers."""
    v = {k: e["computed"] for k, e in ch4.items()}
    assert v["sw1_good_down"] == 1 and v["sw2_good_down"] == 0           # 'within two sweeps'
    assert v["sw1_far_good_down"] > 1 and v["sw1_tight_good_down"] > 1  # 'slower'
    assert v["cold_onebasin_gap"] < 1e-3 < v["cold_gap05"]              # 'nothing happens' to 0.6
    assert v["bnd_detent"] == 1 and v["bnd_fold"] < v["bnd_cap40"]
    assert v["bnd_gap_demo_capped"] > 1e-3 > v["bnd_gap_demo"]          # the cap invents a gap
    assert v["gap_miss_n"] >= 1 and v["gap_miss_kept_gap"] > 1e-3        # 'a start is not a basin'
    assert v["wb_worst"] != 6 and v["wb_mid_worst_is_bad"] == 6         # masking needs leverage
    assert v["fo_half_clipped"] > 0 and v["fo_delta_lo"] < 1 < 2 < v["fo_delta_hi"]
    assert v["e1_max_resid"] < 1.0 and v["e1_huber_mean_w"] == 1.0      # 'the kernel never engages'
    assert v["big_one_share_max"] <= 50.0 + 1e-9 < v["big_two_share"]   # the one-sided bound
    assert v["mon_false"] == 0 and v["mon_first"] > 0 and v["loose_inert"] == 1
    assert v["n_minima_best_is_warm"] == 1 and v["n_minima_one_pair"] == 1
    assert v["ns_lmeds_same"] < 1e-6 and v["ns_gnc_same"] < 1e-6         # consensus, annealing work
    assert v["ns_cluster_gap"] > 1e-3                                    # the cluster's own basin
    assert v["ens4000_all_low"] == 1


# The statements of Chapter 4's prose that a number decides: each is a ledger claim, so the
# build warns (and the ledger test fails) if one stops holding.  Dropping one from the chapter
# fails here.
CLAIMS = ["e1_huber_minus_l2", "l2_lock_dev", "huber_same_fit", "huber_lock_dev", "fo_match",
          "fo_linear_dev", "sensible_gap_max", "cold_onebasin_gap", "bt10_same", "bnd_gap_demo",
          "id_dev", "ct_below_even", "wb_mid_worst_is_bad", "sp_h_dev", "sp_c_dev",
          "trap_right_dev", "h_inl_max", "exf_holds", "exf_match", "exl_is_bar", "exh2_agree",
          "exh2_larger", "ens_mean_diff", "bnd_detent", "n_minima_best_is_warm",
          "n_minima_one_pair", "tr_cap_hit", "ens4000_all_low", "loose_inert"]
CLAIMS += ["sw0_swamped", "sw0_not_masked"]                         # swamping at sweep 0
CLAIMS += ["big14_huber_recovers"]                                  # the 14-residual row
CLAIMS += ["y1000_l2_share", "y1000_l2_moved", "y1000_h_frozen"]    # displacement beside share
CLAIMS += ["far13_h_w", "far_huber_cut"]                            # the far-end leverage
CLAIMS += ["ns_cluster_beyond_c", "ns_cluster_ls_leaves",
           "ns_cluster_ls_to_spurious"]                             # the cluster's basin
CLAIMS += ["eff_dec_z"]                                             # efficiency, decided
CLAIMS += ["n_minima_inlier_pairs_good"]                            # not any two points
CLAIMS += ["guard_w0", "obs_det_identity"]                          # the loop's two details


@pytest.mark.book
@pytest.mark.parametrize("key", CLAIMS)
def test_the_prose_claims_are_ledger_claims_that_hold(ch4, key):
    e = ch4[key]
    assert e["claim_op"] is not None, f"{key} is a record, not a claim"
    assert e["status"] == "holds", (key, e["status"], e["note"])


# -- every number the lesson prints in Chapter 4 is in the ledger ------------------------------

SEED = next((d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt" for d in ROOT.parents
             if (d / "shared" / "seed" / "000_addc9ce4a4578cfb.txt").exists()),
            ROOT.parent / "shared" / "seed" / "000_addc9ce4a4578cfb.txt")
NUMBER = re.compile(r"(?<![\w.])[-\u2212+]?\d(?:[\d,]*\d)?(?:\.\d+)?")
# Every distinct number token of the lesson's "Chapter 4: Showcase" (from its heading to Chapter
# 5's), read once from the lesson's text (which is not part of the repository) and re-read when
# the lesson is at hand.
LESSON_TOKENS = (
    "+0.00308", "+0.003081", "+0.0123092", "+0.9009", "+18.2", "+18.572", "+18.68", "-0.092417",
    "-1", "-1.0", "-1000", "-3.0243", "0", "0.0", "0.0000", "0.003", "0.003081", "0.004", "0.0056",
    "0.0093", "0.01", "0.012", "0.025", "0.0285", "0.0287", "0.03", "0.03370", "0.03700", "0.04",
    "0.041", "0.0414", "0.05", "0.064", "0.0658", "0.0747", "0.0753", "0.081", "0.08850",
    "0.092417", "0.1", "0.11016", "0.11220", "0.16313", "0.18483", "0.18756", "0.2", "0.20",
    "0.200", "0.20113574229", "0.23470", "0.25", "0.250", "0.25710", "0.2625", "0.26251",
    "0.28706", "0.29897", "0.2990", "0.3", "0.30", "0.300", "0.304916967", "0.321", "0.33191",
    "0.33210", "0.333", "0.35", "0.350", "0.35780", "0.395", "0.39570", "0.4", "0.41", "0.421",
    "0.434", "0.471", "0.4710", "0.47750", "0.479", "0.4794", "0.48930", "0.4973", "0.5",
    "0.50173514", "0.51", "0.5364", "0.5365", "0.54", "0.541", "0.57", "0.570", "0.583", "0.5830",
    "0.59840", "0.6", "0.61", "0.677", "0.677090", "0.7", "0.714", "0.717", "0.72", "0.76614",
    "0.7692", "0.7850", "0.78500", "0.789", "0.8", "0.8041", "0.80572", "0.839", "0.8869",
    "0.886950", "0.9", "0.90", "0.90090", "0.90341", "0.9187212", "0.9209", "0.92090", "0.9227",
    "0.923", "0.94", "0.947230", "0.95", "0.952", "0.966", "0.970", "0.973510", "0.978", "0.9854",
    "0.99", "0.992", "0.9999", "00.000", "000", "1", "1.0", "1.000", "1.0000", "1.00000",
    "1.000001", "1.008", "1.03", "1.04419", "1.04613", "1.048", "1.0527711", "1.064", "1.0641471",
    "1.064177", "1.0641771", "1.064190", "1.06419040", "1.064873", "1.0649", "1.065", "1.1428",
    "1.156607", "1.173", "1.2", "1.21", "1.213", "1.218", "1.22", "1.23022", "1.284", "1.33",
    "1.345", "1.357", "1.378", "1.431", "1.4961", "1.5", "1.527", "1.53", "1.531", "1.5385",
    "1.7597", "1.76", "1.8649", "1.86491", "1.89", "1.936", "1.9458", "1.954", "1.9658",
    "1.986645", "1.98972574", "1.989726", "1.989727", "1.99", "1.990", "1.997", "1.9997",
    "1.999739", "10", "10.0000", "10.13", "10.24646", "10.769", "100", "100.0", "1000", "103",
    "106", "107.692", "11", "11.3434", "11.4", "11.43", "11.8278", "113", "114.294", "115", "117",
    "118.462", "12", "12.38", "12.3818", "12.382", "12.38212", "12.7725", "120.000", "129.231",
    "13", "13.0", "13.0753", "13.08", "13.2719", "13.2721", "13.3", "13.31", "13.31880", "13.319",
    "13.3190", "13.4", "1310.000", "14", "14.94", "15.3868", "16", "16.313", "16.6", "16.8053",
    "161.538", "17", "1747.929", "1747.93", "177.40", "178.40", "18.151", "18.3178", "18.423",
    "18.573", "18.756", "18.7564", "18.8", "19", "19.2", "19.2894", "1964", "1974", "1981", "1984",
    "1996", "2", "2.000", "2.008", "2.009", "2.011", "2.013", "2.025", "2.1", "2.14", "2.15732",
    "2.3", "2.3077", "2.5146", "2.5996", "2.59975", "2.600", "2.6389", "2.841", "20", "2019",
    "2020", "2021", "21", "21.0286", "21.538", "22", "23", "230", "24", "24.76", "24.764", "28.7",
    "28.9", "29", "3", "3.0769", "3.2", "3.4126", "3.4127", "3.4750", "3.4873", "3.5076",
    "3.50761", "3.6", "3.7458", "3.8462", "3.9613", "30", "300", "32.308", "34.836", "35", "372",
    "388", "4", "4,000", "4.0", "4.01243", "4.33", "4.39", "4.42", "4.5", "4.6", "4.615", "4.6154",
    "40", "400", "400,2", "41.4", "4275.148", "43.077", "463.3136", "463.314", "48.0", "49.9996",
    "5", "5.33", "5.332", "5.3846", "5.4", "5.40676", "5.6427", "5.683", "5.85", "5.86748", "50",
    "50.0", "50.0000", "53.846", "5400", "55", "57.147", "574", "58", "6", "6.0", "6.130",
    "6.1538", "6.154", "6.21", "6.85", "6.9", "6.92", "6.9231", "60", "600", "6000.8", "600115",
    "60034", "6023.077", "64", "64.615", "65.3846", "65.385", "69.9", "7", "7.1", "7.1057",
    "7.6923", "7.7", "7.727", "7.8", "70", "75.385", "79", "8", "8.0", "8.29950", "8.4615", "80",
    "800", "800,6", "8001.4", "81.8", "85.5", "86.154", "9", "9.0", "9.0134", "9.04647", "9.2",
    "9.2308", "9.5", "9.6609", "9.976", "90", "91.6", "95", "96.7", "96.923", "98.3", "99", "99.2",
    "\u22120.003081", "\u22120.046209", "\u22120.0924", "\u22120.092417", "\u22120.184834",
    "\u22120.2967", "\u22120.3256", "\u22120.74812", "\u22121", "\u22121.046", "\u22121.24713",
    "\u22121000", "\u22121010.303", "\u22121010.3030", "\u221212.38250", "\u221213",
    "\u221213.319", "\u221213.3192", "\u221215.551", "\u221215.65", "\u221217.24", "\u221217.46",
    "\u221217.46050", "\u221217.5", "\u221218.797", "\u221218.7971", "\u22122.26110",
    "\u22123.024", "\u221230", "\u221237.40150", "\u221238.345", "\u22124.2786", "\u221240.300",
    "\u221240.3000", "\u22125.384", "\u22126.2854", "\u22128.5", "\u22128.9133", "\u221286.610",
    "\u221287.958", "\u221288.706", "\u22129", "\u2212937", "\u2212937.04950",
)

# The published fourteen points: tokens of the lesson's code block, checked against the data the
# chapter loads (not results, but they must be the chapter's data).
DATA = {"-3.0243", "0.7692", "1.5385", "2.3077", "3.0769", "3.8462", "5.3846", "6.1538", "6.9231",
        "7.6923", "8.4615", "9.2308", "1.9658", "2.5146", "3.7458", "5.6427", "7.1057", "9.0134",
        "11.3434", "12.7725", "15.3868", "16.8053", "18.3178", "19.2894", "21.0286"}
# Tokens made by the text extraction running adjacent table cells together (each cell is
# ledgered on its own; see TABLES above).
RUN_TOGETHER = {
    "+0.0123092", "0.20113574229", "0.304916967", "0.41", "0.50173514", "0.51", "0.677090",
    "0.76614", "0.80572", "0.886950", "0.90341", "0.9187212", "0.947230", "0.973510", "1.000001",
    "1.03", "1.04419", "1.04613", "1.0527711", "1.0641471", "1.0641771", "1.23022", "1.86491",
    "10.24646", "10.769", "107.692", "118.462", "12.38212", "120.000", "129.231", "13.2721",
    "1310.000", "2.15732", "2.59975", "21.538", "3.50761", "32.308", "372", "4.01243", "43.077",
    "5.40676", "5.86748", "53.846", "6000.8", "600115", "60034", "64.615", "75.385", "8.29950",
    "8001.4", "86.154", "9.04647", "96.923", "\u22120.2967", "\u22120.3256", "\u22120.74812",
    "\u22121.24713", "\u221212.38250", "\u221213.3192", "\u221217.46050", "\u221218.7971",
    "\u22122.26110", "\u221237.40150", "\u22124.2786", "\u22126.2854", "\u22128.9133",
    "\u2212937.04950", "5400", "64", "400,2", "800,6"}
NOT_RESULTS = {
    "0.4": "a width in the list of c values tried (an input)",
    "0.7": "a width in the list of c values tried (an input)",
    "1.2": "a width in the list of c values tried (an input)",
    "1.5": "a width in the list of c values tried (an input)",
    "9.2": "a drag height (an input of the drag table)",
    "9.5": "a drag height (an input of the drag table)",
    "\u22128.5": "the drag floor, a setting of the canvas",
    "\u221230": "a console height (an input of the drag table)",
    "\u22121000": "a console height (an input of the drag table)",
    "-1000": "the console height in the lesson's code",
    "1000": "|r| = 1000 in drill 9, the y = -1000 row (ledgered as drag11_*)",
    "0.9999": "the monitor's upper threshold HI, a setting",
    "1.345": "Huber's constant, a setting (derived in Chapter 3)",
    "0.5365": "the bisection's upper bracket (bnd_cap40 ledgers the boundary)",
    "49.9996": "the L2 bar just above the switch-on, an input (l2_y_49_9996 finds its height)",
    "99": "the RANSAC confidence, a setting",
    "0.99": "'not 0.99, exactly 1': a foil, not a result",
    "103": "10^3 with its superscript flattened",
    "106": "10^6 with its superscript flattened",
    "11": "a point index (i = 11)",
    "19": "IJCV volume 19, and |r| = 19 in drill 9 (the drag floor's residual, drag9_r_c)",
    "24": "CACM volume 24",
    "79": "JASA volume 79",
    "388": "JASA issue 388",
    "1.21": "the code lab's slope, which the source does not contain (big_slope_lesson_note)",
    "55": "the lesson's '~55-70 %' L2 share at 400 residuals; big_one_share_max/big_two_share "
          "record what the construction gives",
    "70": "the lesson's '~55-70 %', as above",
    "30": "the lesson's rough 30x margin; bud_margin_wall records the wall time it implies",
    "0.004": "a bound, ledgered as the claim ens_mean_diff",
}


def chapter4_text():
    lines = SEED.read_text(encoding="utf8").splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Chapter 4: Showcase"))
    end = next(i for i, ln in enumerate(lines) if ln.startswith("Chapter 5: The Field"))
    return "\n".join(lines[start:end])


def token_value(token):
    return float(token.replace("\u2212", "-").replace(",", ""))


@pytest.mark.skipif(not SEED.exists(), reason="the source lesson is not on this machine")
def test_the_token_list_is_the_lessons():
    assert sorted({m.group(0) for m in NUMBER.finditer(chapter4_text())}) == sorted(LESSON_TOKENS)


def test_the_data_tokens_are_the_published_points():
    X, Y = il.bench_points()
    data = set(np.round(np.r_[X, Y], 4))
    assert all(round(token_value(t), 4) in data for t in DATA)


@pytest.mark.book
def test_every_number_the_lesson_prints_is_ledgered(ch4):
    """A token counts as ledgered when some entry's printed value is it (or it in per cent)."""
    printed = [e["printed_value"] for e in ch4.values() if e["printed_value"] is not None]
    years = {t for t in LESSON_TOKENS if re.fullmatch(r"(19|20)\d\d", t)}
    exempt = DATA | RUN_TOGETHER | set(NOT_RESULTS)
    assert exempt <= set(LESSON_TOKENS), "an exemption names a token the lesson does not print"
    missing = set()
    for t in set(LESSON_TOKENS) - years - exempt:
        v = abs(token_value(t))
        if not any(math.isclose(v * f, abs(p), rel_tol=1e-12, abs_tol=1e-15)
                   for p in printed for f in (1.0, 100.0, 0.01)):
            missing.add(t)
    assert not missing, f"lesson numbers with no ledger entry: {sorted(missing, key=token_value)}"
