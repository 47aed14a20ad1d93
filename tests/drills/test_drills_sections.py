"""The drills' references to Chapter 5 point at real places of the built page."""

from __future__ import annotations

import html
import re

import pytest

from course.paths import HTML, ROOT
from drills import sections
from drills.bank import BANK


def test_every_chapter5_row_has_a_label():
    named = [q for q in BANK if "Ch. 5" in q.where]
    assert named, "the bank names Chapter 5 places"
    for q in named:
        assert sections.label(q.where) in sections.LABELS.values(), q.where
    # rows that name no Chapter 5 place get no link
    assert all(sections.label(q.where) is None for q in BANK if "Ch. 5" not in q.where)


def test_the_most_specific_place_wins():
    assert sections.label("Ch. 5 §4, worked example 9") == "ch5-we9"
    assert sections.label("Ch. 5 §4") == "ch5-debugging"
    assert sections.label("Ch. 3, Ch. 5 §3") == "ch5-drills"
    with pytest.raises(KeyError):
        sections.label("Ch. 5 §9")


def test_every_label_is_declared_in_the_chapter_source():
    source = (ROOT / (sections.CHAPTER5 + ".md")).read_text(encoding="utf-8")
    declared = set(re.findall(r"^\(([\w-]+)\)=$", source, flags=re.M))
    assert set(sections.LABELS.values()) <= declared


def _ids(page):
    path = HTML / page
    if not path.exists():
        pytest.fail(f"{path} missing: run `make book`")
    return path, set(re.findall(r'\bid="([^"]+)"', path.read_text(encoding="utf-8")))


@pytest.mark.book
def test_every_label_is_an_anchor_of_the_built_chapter():
    _, ids = _ids(sections.CHAPTER5_HTML)
    missing = sorted(set(sections.LABELS.values()) - ids)
    assert not missing, f"labels with no anchor on the built Chapter 5 page: {missing}"


@pytest.mark.book
def test_the_drills_page_links_each_row_to_its_anchor():
    path, _ = _ids("book/drills.html")
    text = html.unescape(path.read_text(encoding="utf-8"))
    hrefs = set(re.findall(r'href="([^"]+)"', text))
    for q in BANK:
        lab = sections.label(q.where)
        if lab is not None:
            assert f"ch5_field_guide.html#{lab}" in hrefs, q.id
