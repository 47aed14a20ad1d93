"""The rest of issue 28 (items 6-11, 13, the Chapter 5 omissions), against closed forms.

Each number the prose turns on is a ledger entry; here it is re-derived
independently (SciPy's normal and chi-square, or exact arithmetic), and each
claim must read ``holds``.
"""

from __future__ import annotations

import math

import pytest
from scipy.stats import chi2, norm


def entries(ledgers, ch):
    if ch not in ledgers:
        pytest.fail(f"no {ch} ledger in _build/ledger: run `make book`")
    return {e["key"]: e for e in ledgers[ch]["entries"]}


def test_prompt_a_contact_is_not_the_margin(ledgers):
    """Item 8: a zero-mean 40 cm lateral spread passes the 25 cm clearance on
    2 (1 - Phi(0.625)) = 0.532 of passes, not on the 99.3 % outside the planner's margin;
    a strike a week then means about 1.9 passes a week in that state."""
    ch5 = entries(ledgers, "ch5")
    p = 2 * norm.sf(0.25 / 0.40)
    assert p == pytest.approx(0.532, abs=5e-4)
    assert ch5["A_p_contact"]["computed"] == pytest.approx(p, rel=1e-12)
    assert ch5["A_passes_per_strike"]["computed"] == pytest.approx(1 / p, rel=1e-12)
    assert ch5["A_contact_not_margin"]["status"] == "holds"
    # the same number as Chapter 0's, which derives it for the opening
    assert entries(ledgers, "ch0")["p_contact_true"]["computed"] == pytest.approx(p, rel=1e-12)


def test_prompt_c_alarms_on_both_sides(ledgers):
    """Item 6: overlapping windows correlate the learned displacements ((W - s)/W = 0.95 for
    200 samples advanced by 10); Chapter 0's meter at rho 0.9 then reads low while the state
    is overconfident, so the monitor needs the low side and the lag-1 test."""
    ch5 = entries(ledgers, "ch5")
    assert ch5["C_overlap_rho"]["computed"] == pytest.approx(190 / 200)
    for key in ("C_corr_reads_low", "C_corr_state_overconfident", "C_low_alarm_catches",
                "C_lag1_flags"):
        assert ch5[key]["status"] == "holds", key
    # the state's envelope is compared with the honest two-sided 3-sigma share
    assert ch5["C_corr_state_overconfident"]["claim_ref"] == pytest.approx(2 * norm.sf(3))
    # an above-only alarm convicts far fewer of those windows than the low side does
    assert ch5["C_above_only_pc"]["computed"] / 100 < ch5["C_low_alarm_catches"]["computed"]


def test_prompt_d_aliasing_and_its_defences(ledgers):
    """Item 7: d^2 = (3 / 1)^2 = 9 is one DOF's offset (a 1-DOF test, 3.841, rejects it; the
    6-DOF gate, 12.592, does not); two closures one aisle off cancel in their loop; against
    0.3 m of chain drift the offset has d^2 = 100."""
    ch5 = entries(ledgers, "ch5")
    assert ch5["D_gate1"]["computed"] == pytest.approx(chi2.ppf(0.95, 1))
    assert ch5["D_one_dof_rejects"]["status"] == "holds"
    assert ch5["D_aliased_pair_consistent"]["computed"] == 0.0
    assert ch5["D_aliased_pair_consistent"]["status"] == "holds"
    assert ch5["D_chain_rejects"]["computed"] == pytest.approx(100.0)
    assert ch5["D_chain_rejects"]["status"] == "holds"


def test_prompt_b_band_counts_the_imu_rows_and_the_gauge(ledgers):
    """Item 9: 2000 reprojection rows + 9 x 15 IMU rows - (750 - 4) unknowns = 1389 dof;
    expected cost 694.5, above the uncorrected band's top chi2(0.975, 1250)/2 = 675."""
    ch5 = entries(ledgers, "ch5")
    dof = 2000 + 135 - (750 - 4)
    assert dof == 1389
    assert ch5["B_dof_full"]["computed"] == dof
    assert ch5["B_cost_exp_full"]["computed"] == pytest.approx(694.5)
    assert ch5["B_cost_lo_full"]["computed"] == pytest.approx(chi2.ppf(0.025, dof) / 2)
    assert ch5["B_cost_hi_full"]["computed"] == pytest.approx(chi2.ppf(0.975, dof) / 2)
    assert round(chi2.ppf(0.975, 1250) / 2) == 675 < 694.5
    assert ch5["B_naive_band_convicts"]["status"] == "holds"
    # the share of honest windows the uncorrected band would convict, by SciPy directly
    share = 100 * chi2.sf(chi2.ppf(0.975, 1250), dof)
    assert ch5["B_naive_false_alarm"]["computed"] == pytest.approx(share, rel=1e-9)
    assert share > 50


def test_the_normal_reading_of_the_floor_is_one_in_fourteen(ledgers):
    """Item 10: 2 (1 - Phi(1.81)) = 0.0703, one in 14; the lesson's 'one in seven' doubles it."""
    e = entries(ledgers, "ch0")["coincidence_normal_one_in"]
    sig = entries(ledgers, "ch0")["floor_sig_8"]["computed"]
    assert e["computed"] == pytest.approx(1 / (2 * norm.sf(sig)), rel=1e-12)
    assert round(e["computed"]) == 14
    assert e["status"] == "erratum" and "two-sided" in e["note"] + str(e.get("extra"))


def test_mad_is_bounded_not_unharmed(ledgers):
    """Item 11: at 490/1001 contamination the MAD sigma is about six times the clean one."""
    ch5 = entries(ledgers, "ch5")
    ratio = ch5["cs_mad_49"]["computed"] / ch5["cs_mad_inflation"]["computed"]
    assert 0.9 < ratio < 1.1                      # the clean MAD sigma of 1001 normals is near 1
    assert ch5["cs_mad_inflation"]["computed"] > 5
    assert ch5["lesson_mad_survives"]["status"] == "erratum"


def test_the_closing_quote_has_ten_words(ledgers):
    """Omissions: 'It is better to be roughly right than precisely wrong.' counted by hand."""
    ch5 = entries(ledgers, "ch5")
    words = ["It", "is", "better", "to", "be", "roughly", "right", "than", "precisely", "wrong"]
    assert ch5["close_quote_words"]["computed"] == len(words) == 10
    assert ch5["lesson_quote_nine_words"]["status"] == "erratum"


def test_row_one_scale_check_and_row_two_ladder(ledgers):
    """Omissions: (400 - 1) x 4e-4 m^2 = 0.1596 m^2 (0.40 m) of missing process variance; the
    Joseph update costs about twice the naive one (15420 / 7650 flops at n = 15, m = 2)."""
    ch5 = entries(ledgers, "ch5")
    assert ch5["dbg1_missing_var"]["computed"] == pytest.approx(399 * 4e-4)
    assert ch5["dbg1_missing_sd"]["computed"] == pytest.approx(math.sqrt(399 * 4e-4))
    naive = 2 * 15 ** 2 * 2 + 2 * 15 ** 3
    joseph = naive + 2 * 15 ** 3 + 2 * 15 * 2 * 17
    assert ch5["dbg2_joseph_cost"]["computed"] == pytest.approx(joseph / naive)
    assert 1.8 < joseph / naive < 2.2


def test_the_posterior_does_not_collapse_onto_the_prior(ledgers):
    """Chapter 2: information 100 + 100 + 1 + 400 = 601, posterior (1020 + 980 + 12 + 3800) / 601
    = 9.6705 m, sigma 1/sqrt(601) = 0.0408 m: 4.18 posterior sigmas from the 9.5 m prior mean."""
    e = entries(ledgers, "ch2")["lesson_collapses_onto_prior"]
    post = (100 * 10.2 + 100 * 9.8 + 1 * 12.0 + 400 * 9.5) / 601
    z = (post - 9.5) * math.sqrt(601)
    assert z == pytest.approx(4.18, abs=0.01)
    assert e["computed"] == pytest.approx(z, rel=1e-9)
    assert e["status"] == "erratum"
