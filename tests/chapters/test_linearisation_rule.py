"""The range-free linearisation rule stays retired (issue 28, item 1).

The rule said the polar-to-Cartesian linearisation depends on the bearing noise
alone ("range drops out", "coarse bearing, not long range", the bias "as a
fraction of the cross-range spread ... independent of range"). The mean shift
lies along the beam, where the spread is sigma_r, so the governing number is
r sigma_theta^2 / sigma_r, which grows with range (Chapter 1's E[NEES] table).
This scans the book and the drills, whitespace-normalised, for that phrasing.
"""

from __future__ import annotations

import re

import pytest

from course.paths import ROOT

RETIRED = [
    r"range\s+drops\s+out",
    r"not\s+long\s+range",
    r"independent\s+of\s+(the\s+)?range",
    r"bearing\s+noise,\s+not\s+the\s+range",
    r"at\s+any\s+range",
]


def _texts():
    for path in sorted((ROOT / "book").rglob("*.md")) + sorted((ROOT / "drills").rglob("*.py")) \
            + sorted((ROOT / "book").rglob("*.toml")):
        if "_build" in path.parts:
            continue
        yield path.relative_to(ROOT).as_posix(), " ".join(path.read_text().split())


def test_the_scanner_finds_the_old_phrasing():
    old = "and notice that range\n  drops out ... coarse bearing, not long range, is what"
    text = " ".join(old.split())
    assert all(re.search(p, text, re.I) for p in RETIRED[:2])


@pytest.mark.parametrize("pattern", RETIRED)
def test_the_range_free_rule_is_not_taught(pattern):
    found = [where for where, text in _texts() if re.search(pattern, text, re.I)]
    assert not found, f"the range-free linearisation rule ({pattern!r}) is back in: {found}"
