"""Showing a lab function's code on a page -- in the edition being built.

The book has two editions.  The **self-study** edition (the default) shows the
reference solution where a chapter walks through the code a lab asks for.  The
**course** edition (``COURSE_EDITION=student``, what ``make release`` builds for a
graded class) must not: there the same place shows the function's signature as
the student's stub has it and says where it is written.  Chapters call
:func:`lab_source_md` and never read a reference's source themselves, so the
choice is made in one place.
"""

from __future__ import annotations

import inspect
import os
import re
import textwrap
from collections.abc import Callable

#: The environment variable that selects the edition, and its values.
EDITION_VAR = "COURSE_EDITION"
EDITIONS = ("self-study", "student")
_MARKER = re.compile(r"^[ \t]*### (BEGIN|END) SOLUTION[^\n]*\n", re.M)


def edition() -> str:
    """The edition being built: ``"self-study"`` unless ``COURSE_EDITION`` says otherwise."""
    value = os.environ.get(EDITION_VAR, "self-study")
    if value not in EDITIONS:
        raise ValueError(f"{EDITION_VAR} must be one of {EDITIONS}; got {value!r}")
    return value


def body(fn: Callable) -> str:
    """Source of ``fn`` without its docstring and without the solution markers.

    >>> def f(x):
    ...     '''Twice x.'''
    ...     ### BEGIN SOLUTION
    ...     return 2 * x
    ...     ### END SOLUTION
    >>> print(body(f))
    def f(x):
        return 2 * x
    """
    src = textwrap.dedent(inspect.getsource(fn))
    doc = inspect.getdoc(fn)
    if doc is not None:
        tree_doc = re.search(r'^([ \t]*)[rRuU]?("""|\'\'\')', src[src.index(":\n") + 2:], re.M)
        if tree_doc:
            start = src.index(":\n") + 2 + tree_doc.start()
            quote = tree_doc.group(2)
            end = src.index(quote, start + len(tree_doc.group(0))) + len(quote)
            src = src[:start] + src[end:].lstrip(" \t").removeprefix("\n")
    return _MARKER.sub("", src).rstrip("\n")


def lab_source_md(fn: Callable, lab: str) -> str:
    """Markdown for ``fn``'s code on a page: the reference, or (course edition) its signature.

    ``lab`` is the lab's name (``"irls_lab"``), used to say where the function
    is written in the course edition.
    """
    if edition() == "self-study":
        return "```python\n" + body(fn) + "\n```"
    src = textwrap.dedent(inspect.getsource(fn))
    header = src[:src.index(":\n") + 1]               # the def line(s), as written
    return ("```python\n" + header + "\n    ...\n```\n\n"
            f"In this edition of the book the reference solution is not shown: "
            f"`{fn.__name__}` is yours to write in `{lab}` (its docstring is the specification).")
