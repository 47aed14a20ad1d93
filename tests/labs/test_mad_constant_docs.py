"""mad_sigma's constant: every document a student reads says to use MAD_TO_SIGMA, because
the rounded 1.4826 that the formula is usually written with misses the hidden suite's
tolerance (issue 26 item 12).  The decision is "use MAD_TO_SIGMA; 1.4826 is too coarse",
not a looser tolerance: the suite's irls tests compare fits built on the scale too."""

from __future__ import annotations

import re
from statistics import NormalDist

from course.paths import ROOT

#: The places a student reads the formula: the docstring (solution and stub), the lab page,
#: the public check.
DOCS = ["labsolutions/irls_lab/irls_lab/scale.py", "labs/irls_lab/irls_lab/scale.py",
        "labsolutions/irls_lab/irls_lab/__init__.py", "labs/irls_lab/irls_lab/__init__.py",
        "book/labs/irls_lab.md", "labs/irls_lab/tests/test_irls_lab_checks.py"]

#: The hidden suite's relative tolerance on mad_sigma (grader/suites/irls_lab).
SUITE_RTOL = 1e-9


def test_the_rounded_constant_misses_the_suite_tolerance():
    """Why the documents must say it: 1.4826 is 1.5e-6 relative off the exact factor."""
    exact = 1.0 / NormalDist().inv_cdf(0.75)
    rel = abs(1.4826 - exact) / exact
    assert 1e-6 < rel < 2e-6 and rel > SUITE_RTOL


def test_suite_compares_mad_sigma_at_the_stated_tolerance():
    text = "".join(p.read_text() for p in (ROOT / "grader/suites/irls_lab").glob("test_*.py"))
    pattern = r"student\.mad_sigma\([^)]*\),\s*ref\.mad_sigma\([^)]*\),\s*rtol=([0-9e.-]+)"
    calls = re.findall(pattern, text)
    assert calls and {float(c) for c in calls} == {SUITE_RTOL}, calls


def test_no_document_offers_the_rounded_constant_as_the_formula():
    for rel in DOCS:
        text = (ROOT / rel).read_text()
        for m in re.finditer(r"1\.4826(?!\d)", text):
            # the rounded number may appear only where the text warns against it
            around = text[max(0, m.start() - 200): m.end() + 200]
            assert "too coarse" in around or "too\n" in around, (rel, around)
        if rel.endswith("scale.py") or rel.endswith(".md") or "checks" in rel:
            assert "MAD_TO_SIGMA" in text, rel
