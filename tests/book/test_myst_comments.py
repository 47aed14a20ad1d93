"""No prose line of a page starts with ``%``: MyST reads it as a comment and drops it.

A wrapped sentence such as "... with probability {glue:text}`p:.1f`\\n%, then ..."
loses its second half silently (the build neither fails nor warns).  The pages
use no intentional MyST comments, so every ``%`` at the start of a line outside a
code block is such an accident.
"""

from __future__ import annotations

import re

import pytest

from course.paths import BOOK

PAGES = sorted(BOOK.glob("*.md"))
FENCE = re.compile(r"^(`{3,}|~{3,})")


def comment_lines(text: str) -> list[int]:
    """1-based numbers of the lines outside code fences that MyST would read as comments."""
    out, fence = [], None
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line.lstrip())
        if m:
            if fence is None:
                fence = m.group(1)[0] * len(m.group(1))
            elif line.strip().startswith(fence):
                fence = None
            continue
        if fence is None and line.startswith("%"):
            out.append(n)
    return out


def test_the_detector_finds_a_wrapped_percent_and_ignores_code():
    text = "a rate of 5\n%, then more\n```python\n% not prose\n```\nok\n"
    assert comment_lines(text) == [2]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_no_prose_line_starts_with_a_percent_sign(page):
    lines = comment_lines(page.read_text())
    assert not lines, (f"{page.name}: lines {lines} start with '%', which MyST drops as a "
                       "comment; move the '%' to the end of the line before")
