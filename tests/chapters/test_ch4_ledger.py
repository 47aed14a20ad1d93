"""Chapter 4's ledger: every table cell is on the books, and the constructions the chapter
infers are checked here by independent arithmetic.

The generic ledger tests (tests/book) re-derive each verdict from its numbers.
These tests check what is particular to Chapter 4: that the lesson's tables are
ledgered cell by cell, that the reasons the errata give are true (the exact
abscissae, the far-end construction, the 40-sweep cap), and that the drills
shown in the chapter are the drills bank's numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

import irls_lab as il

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
    for key in ("fo_half_ratio", "c_tail_relerr", "gap_peak_claim", "window_min_lesson",
                "far_ratio_min", "bad_r_others_max"):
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
        assert ch4[key]["status"] == "erratum" and "exact abscissae" in ch4[key]["note"]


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
    from scipy.optimize import least_squares
    x, y = il.bench_points()
    m = np.arange(14) != 6
    res = least_squares(lambda t: y[m] - t[0] - t[1] * x[m], x0=[1.0, 2.0], loss="cauchy",
                        f_scale=1.0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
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
    assert v["wb_worst"] != 6 and v["wb_mid_worst_is_bad"] == 1         # masking needs leverage
    assert v["fo_half_clipped"] > 0 and v["fo_delta_lo"] < 1 < 2 < v["fo_delta_hi"]
    assert v["e1_max_resid"] < 1.0 and v["e1_huber_mean_w"] == 1.0      # 'the kernel never engages'
    assert v["big_one_share_max"] <= 50.0 + 1e-9 < v["big_two_share"]   # the one-sided bound
    assert v["mon_false"] == 0 and v["mon_first"] > 0 and v["loose_inert"] == 1
    assert v["n_minima_best_is_warm"] == 1 and v["n_minima_one_pair"] == 1
    assert v["ns_lmeds_same"] < 1e-6 and v["ns_gnc_same"] < 1e-6         # consensus, annealing work
    assert v["ns_cluster_gap"] > 1e-3                                    # the cluster's own basin
    assert v["ens4000_all_low"] == 1
