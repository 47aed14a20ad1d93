"""The diagnosis, the tree and Prompt B against the numbers that decide them (issue 28).

Each claim the prose makes is a ledger claim; these check that it is on the
books with status ``holds`` and, where two chapters state one number, that they
state the same one.  The numbers themselves are re-derived here where a closed
form exists.
"""

from __future__ import annotations

import math

import pytest


def entries(ledgers, ch):
    if ch not in ledgers:
        pytest.fail(f"no {ch} ledger in _build/ledger: run `make book`")
    return {e["key"]: e for e in ledgers[ch]["entries"]}


@pytest.mark.parametrize("ch, key", [
    ("ch0", "diag_q_as_coloured"), ("ch0", "diag_q_above_m"), ("ch0", "diag_rho_below_m"),
    ("ch5", "dbg1_sign_separates"), ("ch5", "tree_refit_beats_huber"),
    ("ch5", "tree_refit_beats_start")])
def test_the_deciding_claims_hold(ledgers, ch, key):
    assert entries(ledgers, ch)[key]["status"] == "holds"


def test_the_starved_q_range_is_the_sensitivity_tables(ledgers):
    """The diagnosis's lag-1 range 0.28-0.47 is the table's starved-Q column at q/r 0.1 to 10,
    and every one of those is above the Bartlett band 1.96/sqrt(50): a starved Q is not white."""
    ch0 = entries(ledgers, "ch0")
    col = [ch0[f"sens_q006_{k}_rho1"]["computed"] for k in ("0p1", "1p0", "10p0")]
    assert ch0["diag_q_rho1_lo"]["computed"] == min(col)
    assert ch0["diag_q_rho1_hi"]["computed"] == max(col)
    assert min(col) > 1.96 / math.sqrt(50)


def test_prompt_b_prices_prediction_as_chapter_one_does(ledgers):
    """Structured prediction, 200 (4 n_r^3 + 2 n_r^2 n_l) / 1e9 = 0.1377 Gflop/s, in both
    chapters."""
    ch1, ch5 = entries(ledgers, "ch1"), entries(ledgers, "ch5")
    expected = 200 * (4 * 15 ** 3 + 2 * 15 ** 2 * 1500) / 1e9
    assert ch5["B_prop_rate"]["computed"] == pytest.approx(expected, rel=1e-12)
    assert ch1["slam_prop_struct_rate"]["computed"] == pytest.approx(expected, rel=1e-12)
    assert ch5["B_upd_rate"]["computed"] == pytest.approx(ch1["slam_upd4_rate"]["computed"],
                                                          rel=1e-12)
    assert "B_jpj" not in ch5                       # the dense J P J^T count is gone
