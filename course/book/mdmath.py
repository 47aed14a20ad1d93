"""Computed values into Markdown and LaTeX derivations: the chapters' one set of helpers.

The hand derivations in the chapters carry numbers at every step.  Those
numbers are computed too: a chapter builds the derivation's Markdown from
its values with these helpers and glues it with :func:`glue_md`, and the page
pastes it with a ``{glue:md}`` directive.  Nothing in a derivation is typed.

``num(x, ".4f")``       one number, as LaTeX (thin-space thousands, ``\\times 10^{k}``)
``matrix(A, ".2f")``    a ``bmatrix`` of numbers
``vector(v, ".4f")``    a row tuple ``(a,\\ b)`` -- LaTeX, so put it inside ``$...$``
``table(header, rows)`` a Markdown table of already formatted cells
``glue_md(key, md)``    glue Markdown for ``{glue:md}``

Every helper returns LaTeX *without* math delimiters (except :func:`table`
and :func:`glue_md`, which are Markdown): the caller decides between inline
``$...$`` and display ``$$...$$``, so a table cell never shows raw TeX.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["num", "matrix", "vector", "table", "glue_md"]


def num(value, spec: str) -> str:
    """Format ``value`` for LaTeX: ``spec`` is a format spec such as ``".4f"``.

    Thousands separators become thin spaces and exponents become
    ``\\times 10^{k}`` so the result reads as mathematics, not as code.  A
    value that rounds to zero prints without a sign, and an exact zero in
    ``e`` format prints as ``0`` rather than ``0.0 \\times 10^{0}``.

    >>> num(12345.678, ",.1f")
    '12\\\\,345.7'
    >>> num(7.46e-36, ".1e")
    '7.5 \\\\times 10^{-36}'
    >>> num(-0.0001, ".2f"), num(0.0, ".1e"), num(-3, "+.0f")
    ('0.00', '0', '-3')
    """
    x = float(value)
    if x == 0.0 and "e" in spec.lower():
        return "0"
    text = format(x, spec)
    if text[:1] in "-+" and not any(ch in "123456789" for ch in text.split("e")[0]):
        text = text[1:]                                    # "-0.00" -> "0.00"
    if "e" in text:
        mant, exp = text.split("e")
        return rf"{mant} \times 10^{{{int(exp)}}}"
    return text.replace(",", r"\,")


def matrix(A: Iterable[Iterable[float]], spec: str) -> str:
    """A LaTeX ``bmatrix`` of the entries of ``A`` (rows of numbers), each via :func:`num`.

    >>> matrix([[1, 0.5], [0.5, 2]], ".1f")
    '\\\\begin{bmatrix}1.0 & 0.5 \\\\\\\\ 0.5 & 2.0\\\\end{bmatrix}'
    """
    rows = (" & ".join(num(v, spec) for v in row) for row in A)
    return r"\begin{bmatrix}" + r" \\ ".join(rows) + r"\end{bmatrix}"


def vector(v: Iterable[float], spec: str) -> str:
    """A tuple ``(a,\\ b,\\ c)`` of the entries of ``v``, each via :func:`num` (LaTeX).

    >>> vector([1.0, -0.0, 2.5], ".1f")
    '(1.0,\\\\ 0.0,\\\\ 2.5)'
    """
    return "(" + r",\ ".join(num(x, spec) for x in v) + ")"


def glue_md(key: str, markdown: str) -> None:
    """Glue a Markdown string for ``{glue:md}`key``` / ```{glue:md} key```."""
    from IPython.display import Markdown
    from myst_nb import glue

    glue(key, Markdown(markdown), display=False)


def table(header: Sequence[str], rows: Iterable[Sequence], align: Sequence[str] | None = None
          ) -> str:
    """A Markdown table from already-formatted cells; ``align`` per column, ``l``/``r``/``c``.

    >>> print(table(["k", "value"], [[1, "0.5"]]))
    | k | value |
    |--:|--:|
    | 1 | 0.5 |
    """
    align = align or ["r"] * len(header)
    marks = {"l": ":--", "r": "--:", "c": ":-:"}
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join(marks[a] for a in align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
