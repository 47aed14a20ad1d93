"""Executing Chapter 4 again gives every number bit for bit (its ensembles are seeded)."""

from __future__ import annotations

import pytest
import reexecute

AGAIN = reexecute.job("ch4_fitting_bench", weight=17, PYTHONHASHSEED="0")


@pytest.mark.slow
@pytest.mark.book
@pytest.mark.background(AGAIN.name)
def test_re_executing_chapter_4_reproduces_its_ledger(ledgers):
    differ = reexecute.changed(ledgers["ch4"], reexecute.ledger(AGAIN.result()))
    assert not differ, f"values that changed between executions: {differ}"
