"""Every chapter opens as Chapters 0-2 do: an "In this chapter" box with what you will be
able to do, what you need first, and the lab it belongs to, before the first paragraph."""

from __future__ import annotations

import re

import pytest

from course.paths import BOOK

CHAPTERS = sorted(BOOK.glob("ch[0-9]_*.md"))
BOX = re.compile(r"```\{admonition\} In this chapter\n(.*?)\n```", re.S)


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_the_chapter_opens_with_its_objectives_prerequisites_and_lab(path):
    text = path.read_text(encoding="utf8")
    box = BOX.search(text)
    assert box, f"{path.name}: no 'In this chapter' box"
    body = box.group(1)
    for part in ("**You will be able to**", "**You need**"):
        assert part in body, f"{path.name}: the box lacks {part}"
    assert re.search(r"\*\*The labs?\.\*\*", body), f"{path.name}: the box names no lab"
    # before any prose: only the heading and hidden cells come first
    before = text[text.index("\n# Chapter"):box.start()]
    prose = [line for line in re.sub(r"```\{code-cell\}.*?\n```", "", before, flags=re.S)
             .splitlines() if line.strip() and not line.startswith("# Chapter")]
    assert not prose, f"{path.name}: prose before the box: {prose[:2]}"
