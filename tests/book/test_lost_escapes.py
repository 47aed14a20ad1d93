"""No TeX command lost to a Python string escape.

Written through a Python string that is not raw, ``\\rho`` becomes a carriage return
and ``ho``, ``\\tfrac`` a tab and ``frac``, ``\\beta`` a backspace: the page then shows
"holding *ho*" (the irls_lab page did) or a formula that does not typeset.  So no page
source holds a control character, no inline formula opens on a line break followed by
the tail of a command whose backslash-letter was eaten (``\\r``, ``\\n``), and no formula
in the built site holds a control character (the chapters' modules write Markdown from
Python strings too).
"""

from __future__ import annotations

import re

import pytest

from course.paths import BOOK, HTML

#: what a lost ``\r`` or ``\n`` leaves at the start of the next line
EATEN_TAILS = re.compile(r"\$\n(ho\b|ho[(_^ $]|ight\b|ight[)\].|]|angle\b|abla\b|ewline\b|"
                         r"olimits\b|eq\b|u\b)")
CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\r]")
SOURCES = sorted(BOOK.rglob("*.md")) + sorted(BOOK.rglob("*.toml"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(BOOK)))
def test_no_page_source_lost_an_escape(path):
    text = path.read_text(encoding="utf8")
    bad = [f"line {text[:m.start()].count(chr(10)) + 1}: {text[m.start() - 20:m.end() + 10]!r}"
           for rx in (CONTROL, EATEN_TAILS) for m in rx.finditer(text)]
    assert not bad, f"{path.name}: a TeX escape was eaten by a Python string: {bad}"


def test_the_detector_finds_what_a_non_raw_string_does():
    lost = "holding $\rho$ and $\tfrac12$"          # deliberately not raw
    assert CONTROL.search(lost)
    assert EATEN_TAILS.search(lost.replace("\r", "\n"))
    assert not EATEN_TAILS.search(r"holding $\rho$, the sum $x$" + "\nhow it works")


MATH = re.compile(r"\\\((.*?)\\\)|\\\[(.*?)\\\]", re.S)


@pytest.mark.book
def test_no_formula_in_the_built_site_holds_a_control_character():
    pages = sorted(HTML.rglob("*.html"))
    assert pages, "run `make book` first (make test does)"
    bad = []
    for page in pages:
        for m in MATH.finditer(page.read_text(encoding="utf8")):
            inline, tex = m.group(1) is not None, m.group(1) or m.group(2) or ""
            # a tab is a control character here too; an inline formula never opens on a
            # line break (a display one may)
            if CONTROL.search(tex.replace("\t", "\x01")) or (inline and re.match(r"\n[a-z]", tex)):
                bad.append(f"{page.relative_to(HTML)}: {tex[:40]!r}")
    assert not bad, bad
