"""Computed, never typed: the prose of a chapter contains no number that a cell computed.

Numbers in a chapter's Markdown must come through a glue role.  The only
literal numbers allowed are the chapter's declared inputs (its data and
settings), listed in the notebook front matter under ``course.inputs``.
Small integers (counts, dimensions, section numbers) and years are ignored.
"""

from __future__ import annotations

import re

import jupytext
import pytest

from course.paths import ROOT

NUMBER = re.compile(r"(?<![\w.])[-\u2212+]?\d(?:[\d,]*\d)?(?:\.\d+)?")


def prose_numbers(markdown: str) -> list[str]:
    t = re.sub(r"```.*?```", " ", markdown, flags=re.S)
    t = re.sub(r"````.*?````", " ", t, flags=re.S)
    t = re.sub(r"\{glue(?::\w+)?\}`[^`]*`", " ", t)
    t = re.sub(r"`[^`]*`", " ", t)
    t = re.sub(r"\$\$.*?\$\$", " ", t, flags=re.S)
    t = re.sub(r"\$[^$]*\$", " ", t)
    t = re.sub(r"\]\([^)]*\)", "]", t)
    t = re.sub(r"<[^>]+>", " ", t)
    t = re.sub(r"\([\w-]+\)=", " ", t)
    out = []
    for m in NUMBER.finditer(t):
        tok = m.group(0)
        digits = re.sub(r"\D", "", tok)
        if "." not in tok and len(digits) < 3:
            continue                                  # counts, dimensions, small settings
        if re.fullmatch(r"(19|20)\d\d", tok):
            continue                                  # years in citations
        out.append(tok)
    return out


def test_the_scanner_sees_typed_results():
    md = "NIS is 400 here, {glue:text}`nis:.0f` there, $x = 0.25$ and `0.5` in code; in 2017."
    assert prose_numbers(md) == ["400"]


CHAPTERS = sorted((ROOT / "book").glob("ch*.md"))


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.name)
def test_no_computed_number_is_typed(path):
    nb = jupytext.read(path)
    allowed = set(nb.metadata.get("course", {}).get("inputs", []))
    typed = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            typed += [n for n in prose_numbers(cell.source) if n not in allowed]
    assert not typed, (f"{path.name} types numbers that are not declared inputs (glue them, "
                       f"or list genuine inputs under course.inputs): {sorted(set(typed))}")
