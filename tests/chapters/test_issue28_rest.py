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
