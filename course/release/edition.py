"""The course edition's page sources: what the student site is built from.

:func:`course.release.bundle.build_edition_site` builds the book from a copy of the
tracked tree; :func:`prepare` edits that copy (never the instructor's tree) so the
student site has

* no **instructor-only page** (:data:`INSTRUCTOR_PAGES`: the instructor guide holds
  every static-check and review-flag rule, the spy's limits and the time budgets):
  its source is deleted and its ``_toc.yml`` entry removed, so neither the page nor
  its ``_sources`` copy is built;
* no **self-study-only passage**: text between ``<!-- self-study-only -->`` and
  ``<!-- /self-study-only -->`` in a page source is dropped (e.g. the intro's "clone
  the course repository and ``make venv``", which a student holding the bundle cannot
  do, and its link to the instructor guide);
* the **course-edition passages**: an HTML comment ``<!-- course-edition: TEXT -->``,
  invisible in the self-study edition, becomes ``TEXT``;
* the **student's words** (:data:`STUDENT_WORDS`): "from the repository root" on a page
  becomes the bundle's top folder, which is what a student has.

The leak check refuses any instructor-only page in a bundle as well
(:data:`course.release.leaks.INSTRUCTOR_PAGE_NAMES`), so a page that escaped this
step still stops the zip.
"""

from __future__ import annotations

import re
from pathlib import Path

#: Pages (``_toc.yml`` names, no suffix) that only the instructor's site has.
INSTRUCTOR_PAGES = ("book/instructor_guide",)
#: A self-study-only passage (markers on their own, the text between them dropped).
SELF_STUDY_ONLY = re.compile(r"<!-- self-study-only -->.*?<!-- /self-study-only -->",
                             re.DOTALL)
#: A course-edition passage: the comment's text is the passage.
COURSE_ONLY = re.compile(r"<!-- course-edition: (.*?) -->", re.DOTALL)
#: A student holding the bundle has no repository: the lab pages' "from the repository
#: root" is, for them, the bundle's top folder (where ``pytest labs/<lab>`` works the same).
STUDENT_WORDS = ((re.compile(r"\b(F|f)rom the repository root"),
                  r"\1rom the top folder of your bundle (the one holding `labs/`)"),)


def edit_page(text: str) -> str:
    """A page source as the course edition reads it (markers must be balanced).

    >>> edit_page("a <!-- self-study-only -->b<!-- /self-study-only --> c"
    ...           "<!-- course-edition: d -->")
    'a  cd'
    """
    opens, closes = text.count("<!-- self-study-only -->"), text.count("<!-- /self-study-only -->")
    if opens != closes:
        # Fail closed: an unclosed marker would otherwise leave the passage in.
        raise ValueError(f"unbalanced self-study-only markers ({opens} open, {closes} close)")
    return COURSE_ONLY.sub(lambda m: m.group(1), SELF_STUDY_ONLY.sub("", text))


def prepare(work: Path) -> list[str]:
    """Edit the tree copy at ``work`` into the course edition's sources; return what
    was removed (``_toc.yml`` names).  Raises if an instructor page is not in the toc:
    a renamed page must not slip into the student site unnoticed."""
    toc = work / "_toc.yml"
    text = toc.read_text()
    for page in INSTRUCTOR_PAGES:
        entry = re.compile(rf"^[ \t]*- file: {re.escape(page)}[ \t]*\n", re.MULTILINE)
        text, n = entry.subn("", text)
        if n != 1:
            raise ValueError(f"{page} is not listed once in {toc} (found {n})")
        for suffix in (".md", ".ipynb"):
            (work / f"{page}{suffix}").unlink(missing_ok=True)
    toc.write_text(text)
    for src in sorted((work / "book").rglob("*.md")):
        old = src.read_text(encoding="utf-8")
        new = edit_page(old)
        for pattern, words in STUDENT_WORDS:
            new = pattern.sub(words, new)
        if new != old:
            src.write_text(new, encoding="utf-8")
    return list(INSTRUCTOR_PAGES)
