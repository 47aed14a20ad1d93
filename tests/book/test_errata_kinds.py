"""The explained statuses (not errors of the lesson) and the Errata page that counts them.

Unit tests of ``course.book.ledger``'s four explained statuses, of the audit that
re-derives them from the JSON, and of ``course.book.sphinxext.errata_groups``;
then the built book: Chapter 4's frozen-listing differences are one erratum,
not thirty, and the page lists the errata first with the count of each kind.
"""

from __future__ import annotations

import re

import pytest
from audit import verdict_errors

from course.book.ledger import Ledger, Status
from course.book.sphinxext import ERRATA_GROUPS, errata_groups
from course.paths import HTML


def _one(**kw):
    led = Ledger("t", glue=False)
    led.record("k", kw.pop("value"), kw.pop("printed"), **kw)
    return led.entries["k"]


@pytest.mark.parametrize("kw, status", [
    # 0.5694 against 0.570: under one unit of the last digit
    (dict(value=0.5694, printed="0.570", erratum="rounds to 0.569", kind="last digit"),
     Status.LAST_DIGIT),
    # two units exactly is still a last-digit difference; 2.2 units is not
    (dict(value=0.568, printed="0.570", erratum="two units", kind="last digit"), Status.LAST_DIGIT),
    (dict(value=0.5678, printed="0.570", erratum="2.2 units", kind="last digit"), Status.DISAGREES),
    (dict(value=0.5701, printed="0.570", erratum="agrees after all", kind="last digit"),
     Status.DISAGREES),
    (dict(value=0.5694, printed="0.570", kind="last digit"), Status.DISAGREES),    # no reason
    (dict(value=1.9534, printed="1.954", erratum="exact x give 1.954", kind="exact abscissae",
          alt_value=1.9541), Status.EXACT_ABSCISSAE),
    (dict(value=1.9534, printed="1.954", erratum="exact x give 1.954", kind="exact abscissae",
          alt_value=1.9530), Status.DISAGREES),                  # the exact x do not give it
    (dict(value=1.9534, printed="1.954", erratum="exact x", kind="exact abscissae"),
     Status.DISAGREES),                                          # no alternative value stated
    (dict(value=0.6155, printed="0.61", erratum="another draw", kind="other draw"),
     Status.OTHER_DRAW),
    (dict(value=2.8409, printed="2.841", reconstructed="pull inferred from this table"),
     Status.RECONSTRUCTED),
    (dict(value=2.8500, printed="2.841", reconstructed="pull inferred from this table"),
     Status.DISAGREES),
])
def test_an_explained_status_is_checked_like_an_erratum(kw, status):
    e = _one(**kw)
    assert e.status is status, e.note


def test_a_kind_that_is_no_explained_status_is_refused():
    with pytest.raises(ValueError):
        _one(value=0.5694, printed="0.570", erratum="why", kind="erratum")


def _json(**kw):
    from dataclasses import asdict
    d = asdict(_one(**kw))
    d["status"] = str(d["status"])
    return d


def test_the_audit_rederives_the_explained_statuses():
    good = _json(value=0.5694, printed="0.570", erratum="rounds to 0.569", kind="last digit")
    assert verdict_errors("t", good) == []
    bad = dict(good, computed=0.5600)                       # tampered: 10 units away
    assert verdict_errors("t", bad)
    exact = _json(value=1.9534, printed="1.954", erratum="the exact x give 1.954",
                  kind="exact abscissae", alt_value=1.9541)
    assert verdict_errors("t", exact) == []
    assert verdict_errors("t", dict(exact, alt_value=1.9))
    rec = _json(value=2.8409, printed="2.841", reconstructed="pull inferred from this table")
    assert verdict_errors("t", rec) == []
    assert verdict_errors("t", dict(rec, computed=2.9))


def test_errata_groups_list_the_errata_first_with_counts():
    entries = [{"status": s, "key": s} for s in
               ("agrees", "exact abscissae", "erratum", "last digit", "last digit", "holds",
                "other draw", "reconstructed", "erratum")]
    groups = errata_groups({"ch9": {"title": "Chapter 9", "entries": entries}})
    assert [g["statuses"] for g in groups] == [g[0] for g in ERRATA_GROUPS]
    assert groups[0]["statuses"] == ("erratum", "DISAGREES")
    assert [g["count"] for g in groups] == [2, 1, 2, 1, 1]
    assert [e["key"] for e in groups[0]["chapters"][0][2]] == ["erratum", "erratum"]


# ------------------------------------------------------------------ the built book
@pytest.mark.book
def test_no_erratum_is_only_the_frozen_listings_rounding(ledgers):
    ch4 = {e["key"]: e for e in ledgers["ch4"]["entries"]}
    exact = [k for k, e in ch4.items() if e["status"] == "exact abscissae"]
    assert len(exact) >= 20
    stray = [k for k, e in ch4.items() if e["status"] == "erratum"
             and e["note"].startswith("the lesson computed with the exact abscissae")]
    assert not stray
    listing = ch4["listing_x_rounding"]
    assert listing["status"] == "erratum" and f" {len(exact)} values " in listing["note"]
    assert 0 < listing["computed"] <= 5e-5                  # four decimals: half a unit of 1e-4


@pytest.mark.book
def test_the_far_end_cells_are_reconstructed_not_agreeing(ledgers):
    ch4 = {e["key"]: e for e in ledgers["ch4"]["entries"]}
    cells = [f"far_{n}_{c}" for n in ("l2", "huber", "cauchy")
             for c in ("a", "b", "sa", "sb", "ratio", "err")]
    assert {ch4[k]["status"] for k in cells} == {"reconstructed", "last digit"}
    assert sum(ch4[k]["status"] == "reconstructed" for k in cells) == 17


@pytest.mark.book
def test_the_errata_page_shows_each_kinds_count_errata_first(ledgers):
    html = re.sub(r"\s+", " ", (HTML / "book" / "errata.html").read_text())
    groups = errata_groups(ledgers)
    positions = []
    for g in groups:
        if g["count"]:
            heading = f"{g['title']} ({g['count']})".replace("'", "&#8217;")
            assert heading in html or heading.replace("&#8217;", "'") in html, heading
            positions.append(html.find(g["title"].split("'")[0] + " ("))
    assert positions == sorted(positions) and groups[0]["count"] > 0
    summary = "; ".join(f"{g['title'].lower()}: {g['count']}" for g in groups)
    assert summary.replace("'", "&#8217;") in html or summary in html
