"""Where a drill comes from in Chapter 5: the section a row's ``where`` names, as a page anchor.

Rows of the bank say where the lesson asks them (``"Ch. 5 §7 row 1"``,
``"Ch. 5 §3, worked example 5"``, ``"Ch. 1, Ch. 5 §1b(a)"``).  The book's
Chapter 5 labels each of those places; :data:`LABELS` maps the section (or
worked example) to its label, which Sphinx also uses as the HTML anchor, so
the drills page can link a row to the place it comes from and the studio can
print the address.  The tests check every label against the built page.
"""

from __future__ import annotations

import re

#: The Chapter 5 page (its docname, and the built file).
CHAPTER5 = "book/ch5_field_guide"
CHAPTER5_HTML = CHAPTER5 + ".html"

#: Section or worked example of Chapter 5 -> the label of that place in the chapter.
LABELS = {
    "§1": "ch5-cheat-sheet",
    "§1b": "ch5-derivations",
    "§1b(a)": "ch5-derive-a",
    "§1b(b)": "ch5-derive-b",
    "§1b(c)": "ch5-derive-c",
    "§1b(d)": "ch5-derive-d",
    "§2": "ch5-design",
    "§3": "ch5-drills",
    "§4": "ch5-debugging",
    "§5": "ch5-classical-modern",
    "§6": "ch5-reading",
    "§7": "ch5-numbers-drill",
    "worked example 1": "ch5-we1",
    "worked example 5": "ch5-we5",
    "worked example 6": "ch5-we6",
    "worked example 7": "ch5-we7",
    "worked example 8": "ch5-we8",
    "worked example 9": "ch5-we9",
}

_CH5 = re.compile(r"Ch\. 5 (?P<section>§\d+[a-z]?(?:\([a-z]\))?)"
                  r"(?:,? (?P<example>worked example \d+))?")


def label(where: str) -> str | None:
    """The Chapter 5 label a row's ``where`` points at, or None if it names no Chapter 5 place.

    The most specific place wins: a worked example over its section.

    Raises
    ------
    KeyError
        If ``where`` names a Chapter 5 section or worked example that has no label.

    Examples
    --------
    >>> label("Ch. 5 §7 row 1"), label("Ch. 5 §3, worked example 5"), label("Ch. 4 drill 1")
    ('ch5-numbers-drill', 'ch5-we5', None)
    >>> label("Ch. 1, Ch. 5 §1b(a)")
    'ch5-derive-a'
    """
    m = _CH5.search(where)
    if not m:
        return None
    key = m.group("example") or m.group("section")
    return LABELS[key]


def address(where: str) -> str | None:
    """``book/ch5_field_guide.html#<label>`` for a row's ``where`` (None outside Chapter 5)."""
    lab = label(where)
    return None if lab is None else f"{CHAPTER5_HTML}#{lab}"
