"""The book's drills page and the bank agree (needs the built book: make test builds it)."""

from __future__ import annotations

import html
import re

import pytest

from course.paths import HTML
from drills.bank import BANK, BY_ID
from drills.book import ledger_key

pytestmark = pytest.mark.book


def _page():
    path = HTML / "book" / "drills.html"
    if not path.exists():
        pytest.fail(f"{path} missing: run `make book`")
    text = html.unescape(path.read_text(encoding="utf-8"))
    text = text.replace("\u2018", "'").replace("\u2019", "'").replace("\u201c", '"')
    return re.sub(r"\s+", " ", text.replace("\u201d", '"'))


def test_every_row_is_on_the_page_with_its_answer_in_a_dropdown():
    page = _page()
    assert page.count("sd-dropdown") >= len(BANK)
    for q in BANK:
        item = q.item()
        assert re.sub(r"\s+", " ", item.text) in page, q.id
        assert q.show(item.solution.value) in page, q.id


def test_ledger_holds_the_banks_computed_answers(ledgers):
    entries = {e["key"]: e for e in ledgers["drills"]["entries"]}
    for q in BANK:
        sol = q.item().solution
        for i, pr in enumerate(q.printed):
            e = entries[ledger_key(q, i)]
            value = sol.value if not pr.part else sol.parts[pr.part]
            assert e["computed"] == pytest.approx(value / pr.scale, rel=1e-9), e["key"]
            assert e["printed"] == pr.text


def test_rows_flagged_wrong_are_errata_and_only_those(ledgers):
    errata = {e["key"] for e in ledgers["drills"]["entries"] if e["status"] == "erratum"}
    flagged = {q.id for q in BANK if q.erratum}
    assert flagged == {"flops-1515", "nis-window-sd", "p5-mac-total", "p9-tail-sum", "p11-basin"}
    for qid in flagged:
        keys = {ledger_key(BY_ID[qid], i) for i in range(len(BY_ID[qid].printed))}
        assert keys & errata, qid
    page = _page()
    assert len(re.findall(r'See <a [^>]*href="errata.html"', page)) == len(flagged)


def test_lesson_printed_numbers_through_the_ledger(printed):
    """Spot checks against the lesson's own figures (as the ledger read them)."""
    p = printed["drills"]
    assert BY_ID["gate-2d"].item().solution.value == pytest.approx(p["gate_2d__1"], abs=5e-4)
    assert BY_ID["r-d2-keep"].item().solution.value == pytest.approx(p["r_d2_keep"], abs=5e-3)
    assert BY_ID["r-weight-mad"].item().solution.value == pytest.approx(p["r_weight_mad"], abs=5e-5)
    assert BY_ID["r-weight-std"].item().solution.value == pytest.approx(p["r_weight_std"], abs=5e-4)
    assert BY_ID["r-trace"].item().solution.value == pytest.approx(p["r_trace"], abs=5e-7)
    assert BY_ID["r-det"].item().solution.value == pytest.approx(p["r_det"], abs=5e-9)
    assert BY_ID["r-prior-worth"].item().solution.value == pytest.approx(p["r_prior_worth"])
