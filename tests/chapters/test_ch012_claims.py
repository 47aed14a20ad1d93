"""Chapters 0-2: the corrected claims of the expert review stay in the ledgers, decided.

The generic ledger tests (tests/book) re-derive every verdict from its numbers;
this file checks that the entries deciding the review's items exist with the
verdict the prose relies on (a claim that holds, or the lesson's claim recorded
as an erratum), so that deleting one cannot pass silently.  The values they are
decided by come from independent computations in the chapters (the exact law
of rho1 by Imhof's integral, checked against simulation in
tests/numerics/test_lag1_null.py; seeded ensembles; closed forms).
"""

from __future__ import annotations

import json

import pytest

from course.paths import LEDGER_DIR

EXPECTED = {
    "ch0": {
        "rho8_convicts": "holds",                  # item 1: eight samples can convict
        "lesson_8_cannot_convict": "erratum",
        "coincidence_one_in": "erratum",           # ... and the "one in fourteen" corrected
        "sim_p_8_matches_exact": "holds",
        "predictable_pct": "erratum",              # item 2: rho^2, not rho
        "meter_rho09_nis_falls": "holds",          # item 3: NIS falls, the state is overconfident
        "meter_rho09_out3_ens": "holds",
        "lesson_rho09_underconfident": "erratum",
        "bias_risk_log10": "holds",                # item 4: a bias is not linear in risk
        "lesson_bias_linear": "erratum",
        "offset_exceeds_clearance": "holds",
        "fwd_same_order_k12": "holds",             # item 5: forward errors of the same order
        "vec_raw_white": "holds",                  # item 10: raw components are already white
        "meter_seed0_convicts": "holds",           # the meter's honest default, stated
        "meter_honest_convict_size": "holds",
        "fig1_err_stays": "holds",                 # figure 1 shows the scenario
    },
    "ch1": {
        "lesson_prediction_impossible": "erratum",  # item 6
        "slam_update_dominates": "holds",
        "kd_same_set": "holds",                     # item 11
        "amr_pairs_kd": "erratum",
        "amr_gate_lesson_sum": "erratum",
        "ex1_chi_undercovers": "holds",             # item 12: the five-sample ellipse
        "ex1_pred_covers": "holds",
        "mc25_shift": "agrees",                     # the rounded "90 cm" is not an erratum
    },
    "ch2": {
        "fm2_pulled_to_prior": "holds",             # item 8
        "fm2_intercept_towards": "holds",
        "fm2_slope_away": "holds",
        "ex_cost_mean_is_dof": "holds",             # item 9: the cost as a chi-square test
    },
}


def entries(chapter: str) -> dict[str, dict]:
    path = LEDGER_DIR / f"{chapter}.json"
    if not path.exists():
        pytest.skip(f"{path} is missing: run make book")
    return {e["key"]: e for e in json.loads(path.read_text())["entries"]}


@pytest.mark.parametrize("chapter", sorted(EXPECTED))
def test_the_review_claims_are_recorded_with_their_verdicts(chapter):
    got = entries(chapter)
    missing = sorted(set(EXPECTED[chapter]) - set(got))
    assert not missing, f"{chapter}: entries missing from the ledger: {missing}"
    wrong = {k: got[k]["status"] for k, v in EXPECTED[chapter].items() if got[k]["status"] != v}
    assert not wrong, f"{chapter}: unexpected verdicts {wrong}"


def test_the_n8_verdict_uses_the_exact_law():
    got = entries("ch0")
    crit, p = got["exact_crit_8"]["computed"], got["exact_p_8"]["computed"]
    assert 0.55 < crit < 0.58 < 0.6405 < 1.96 / 8 ** 0.5      # the 0.56, below 0.693
    assert 0.018 < p < 0.025                                   # the 0.021
