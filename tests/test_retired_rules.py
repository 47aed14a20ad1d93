"""Wrong rules the course once taught must not come back, in the book, the drills or the sims.

Each phrase below is the retired wording of a rule the book's own results refute
(issue 28); the test fails if any of them reappears, whitespace and case ignored
(a Markdown line break cannot hide one).  The positive side -- what the text says
instead -- is held by the ledger claims named next to each group.
"""

from __future__ import annotations

import re

import pytest

from course.paths import ROOT

RETIRED = {
    # NIS direction (ch0 diag_q_above_m / diag_rho_below_m / diag_q_as_coloured, ch5
    # dbg1_sign_separates): a starved Q colours the innovations too, and correlated
    # measurements pull NIS below m, so whiteness cannot say which cause it is
    "whiteness decides the cause": (
        "white innovations send me to q",
        "lag-1 outside: correlated measurements",
        "outside: correlated measurements",
        "tells me which of the two lies it is",
        "separates correlated measurements from an under-modelled q",
        "the whiteness check first",
        "autocorrelation first",
        "to find which cause it is",
    ),
    # a convex kernel has one minimum (tests/sims/test_decision_tree_consensus.py, ch5
    # tree_refit_beats_huber): a consensus start does nothing for Huber with a fixed scale
    "a consensus start for a convex kernel": (
        "no longer trusted to find the right basin",
        "then irls from that start",
        "the kernel refines them",
        "least-squares start sits in the wrong basin",
        "start irls from a consensus fit",
        "consensus, then a robust polish",
    ),
    # Chapter 1's erratum: structured prediction is 0.14 Gflop/s, not a dense n^3
    "dense propagation as the cost of EKF-SLAM": (
        "one propagation ≈",
        "hopeless at 200 hz",
    ),
    # relinearising fixes a stale linearisation point, not E[f(x)] - f(E[x])
    "relinearisation cures the second-order bias": (
        "removes the bias an ekf",
        "relinearisation cures",
        "cures a real bias",
    ),
}

SOURCES = sorted([*ROOT.glob("book/**/*.md"), *ROOT.glob("drills/*.py"),
                  *ROOT.glob("course/sims/*.py"), *ROOT.glob("course/sims/js/*.js")])


def normalised(text: str) -> str:
    return re.sub(r"\s+", " ", text).lower()


def test_the_scan_sees_the_sources():
    names = {p.name for p in SOURCES}
    assert {"ch0_lying_filter.md", "ch5_field_guide.md", "prompts.py", "decision_tree.py",
            "decision-tree.js"} <= names


def test_the_scan_sees_a_phrase_across_a_line_break():
    assert "white innovations send me to q" in normalised("White innovations send\nme to Q")


@pytest.mark.parametrize("rule", sorted(RETIRED))
def test_a_retired_rule_does_not_come_back(rule):
    hits = []
    for path in SOURCES:
        text = normalised(path.read_text(encoding="utf-8"))
        hits += [f"{path.relative_to(ROOT)}: {phrase!r}" for phrase in RETIRED[rule]
                 if phrase in text]
    assert not hits, f"{rule}, retired, is taught again: " + "; ".join(hits)


def test_the_diagnosis_checklist_teaches_the_directions():
    """The drills' out-loud checklist says which way each cause moves NIS, and that whiteness
    cannot separate a starved Q from correlated measurements."""
    from drills.prompts import all_prompts
    lines = normalised(" ".join(all_prompts()["diagnosis"].checklist))
    assert "above m" in lines and "below m" in lines
    assert "cannot separate" in lines and "colours the innovations too" in lines
    b = normalised(" ".join(all_prompts()["B"].checklist))
    assert "0.14 gflop/s" in b and "does not remove the second-order bias" in b
