"""The worked-number ledger of the built book.

Every number in a chapter's prose is a glued ledger entry; every entry either
agrees with what the lesson printed, is new, is a measurement, is a claim that
holds, or is an erratum that says why the lesson is wrong.  These tests re-derive each verdict
from the recorded numbers instead of trusting the status field.
"""

from __future__ import annotations

import re

import pytest
import yaml
from audit import verdict_errors

from course.book.ledger import parse_printed
from course.paths import HTML, ROOT

GLUE_ROLE = re.compile(r"\{glue(?::text)?\}`([^`]+)`")


def _chapters_with_ledgers():
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    return cfg["sphinx"]["config"]["course_ledger_docs"]


def _chapter_id(ledgers, docname):
    for cid, led in ledgers.items():
        if led.get("docname") == docname:
            return cid
    return None


def test_every_ledgered_chapter_wrote_its_ledger(ledgers):
    """Each chapter listed in course_ledger_docs published a ledger in the build."""
    missing = [d for d in _chapters_with_ledgers() if _chapter_id(ledgers, d) is None]
    assert not missing, f"chapters without a ledger in _build/ledger: {missing}"


def _entries(ledgers):
    for cid, led in ledgers.items():
        for e in led["entries"]:
            yield cid, e


def test_no_unexplained_disagreement(ledgers):
    """No entry disagrees with the lesson without an erratum."""
    bad = [f"{cid}:{e['key']} computed {e['computed']!r}, lesson printed {e['printed']!r}"
           for cid, e in _entries(ledgers) if e["status"] == "DISAGREES"]
    assert not bad, "unexplained disagreements with the lesson:\n" + "\n".join(bad)


def test_each_verdict_follows_from_the_numbers(ledgers):
    """'agrees' means within tolerance, 'holds' that the claim's comparison holds,
    'erratum' that it does not, with a reason; re-derived from the JSON."""
    bad = []
    for cid, e in _entries(ledgers):
        if e["status"] != "DISAGREES":          # reported by the test above
            bad += verdict_errors(f"{cid}:{e['key']}", e)
    assert not bad, "\n".join(bad)


def test_monte_carlo_tolerances_are_stated(ledgers):
    """A tolerance wider than the printed precision says where it comes from."""
    unstated = []
    for cid, e in _entries(ledgers):
        if e["printed"] is None or e["tolerance"] is None or e["tolerance_basis"] == "log10":
            continue
        _, half_unit, _ = parse_printed(e["printed"])
        if e["tolerance"] > half_unit * (1 + 1e-9) and e["tolerance_basis"] in (
                None, "", "half a unit in the last printed digit"):
            unstated.append(f"{cid}:{e['key']}")
    assert not unstated, f"tolerances wider than the printed digits, with no reason: {unstated}"


def _glue_keys(md_text):
    keys = set()
    for m in GLUE_ROLE.finditer(md_text):
        ref = m.group(1)
        key = ref.rsplit(":", 1)[0] if ":" in ref else ref
        keys.add(key.split("::")[-1])
    return keys


@pytest.mark.parametrize("docname", _chapters_with_ledgers())
def test_every_number_pasted_in_the_prose_is_a_ledger_entry(ledgers, docname):
    """Every {glue:text} in a chapter names a ledger entry (nothing glued off the books)."""
    cid = _chapter_id(ledgers, docname)
    assert cid, docname
    text = (ROOT / f"{docname}.md").read_text()
    keys = _glue_keys(text)
    recorded = {e["key"] for e in ledgers[cid]["entries"]}
    recorded |= {k + "_sci" for k in recorded}          # the x10^k rendering of an entry
    missing = sorted(keys - recorded)
    assert not missing, f"{docname} pastes glue keys that are not ledger entries: {missing}"


def test_errata_page_lists_every_erratum(ledgers):
    """The generated Errata page shows each erratum's (and each explained difference's) reason."""
    html = (HTML / "book" / "errata.html").read_text()
    html = re.sub(r"\s+", " ", html)
    for cid, e in _entries(ledgers):
        if e["status"] in ("erratum", "exact abscissae", "last digit", "other draw",
                           "reconstructed"):
            reason = re.sub(r"\s+", " ", e["note"]).replace("&", "&amp;").replace("<", "&lt;")
            assert reason[:60].replace('"', "&quot;") in html or reason[:60] in html, \
                (cid, e["key"])
