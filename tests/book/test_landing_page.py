"""The landing page's chapter table is the table of contents' Chapters part: every chapter,
in order, linked, titled as its page is, and none announced as unwritten."""

from __future__ import annotations

import re

import yaml

from course.paths import BOOK, ROOT

ROW = re.compile(r"^\|\s*(\d+)\s*\|\s*\[([^\]]+)\]\(([^)]+)\)\s*\|", re.M)


def _toc_chapters() -> list[str]:
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    part = next(p for p in toc["parts"] if p["caption"] == "Chapters")
    return [c["file"] for c in part["chapters"]]


def test_the_chapter_table_is_the_tocs_chapters():
    intro = (BOOK / "intro.md").read_text()
    table = intro[intro.index("## The chapters"):]
    rows = ROW.findall(table)
    assert [f"book/{link.removesuffix('.md')}" for _, _, link in rows] == _toc_chapters()
    for number, title, link in rows:
        heading = re.search(r"^# (.+)$", (BOOK / link).read_text(), re.M).group(1)
        assert heading == f"Chapter {number}: {title}", (heading, number, title)


def test_no_chapter_is_announced_as_unwritten():
    intro = (BOOK / "intro.md").read_text().lower()
    for phrase in ("in preparation", "not written yet", "coming soon"):
        assert phrase not in intro, phrase
