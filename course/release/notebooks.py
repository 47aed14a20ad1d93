"""The chapters' downloadable notebooks, made to read correctly in plain Jupyter.

The site offers each chapter's executed notebook (``site/_sources/<page>.ipynb``).
Its prose still holds MyST's glue markup, which only Jupyter Book renders:
``{glue:text}`key:fmt``` roles and ``{glue:md}`` / ``{glue:figure}`` blocks, so
plain Jupyter would show ``{glue:text}`ex1_sd:.4f``` where the book shows a number.
:func:`readable` replaces each with what the book shows, taken from the glued
outputs of the same executed notebook:

* a text role by the glued ``text/plain`` formatted as myst-nb formats it
  (:func:`myst_nb.core.variables.format_plain_text`, the book's own function);
* a markdown role or block by the glued ``text/markdown``;
* a figure block by the glued image, attached to the cell (``attachment:``),
  followed by its caption;

and puts a first markdown cell saying what the notebook is and that re-running
it needs the course's self-study (instructor) repository.  A glue reference
whose value is not in the notebook is an error, never left in the text.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

#: The first cell of every downloadable notebook.
NOTE_ID = "course-release-note"
NOTE = """\
> **About this notebook.** This is a chapter of *Uncertainty, Least Squares & Robust
> Costs* as the course's book was built: every output is the one the book shows, and
> every number in the text has been filled in from those outputs, so it reads as it is
> in plain Jupyter. **Re-running it needs the instructor repository** (the course's
> self-study repository, with its `course` package and reference lab packages), which is
> not part of the student bundle: run the cells there, or read them here.
"""

_ROLE = re.compile(r"\{glue(?::(?P<kind>[a-z]*))?\}`(?P<body>[^`]+)`")
_BLOCK = re.compile(
    r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|:{3,})[ \t]*\{glue(?::(?P<kind>[a-z]+))?\}"
    r"[ \t]*(?P<key>[^\s`]+)[ \t]*\n(?P<body>.*?)^[ \t]*(?P=fence)[ \t]*$",
    re.M | re.S)
_OPTION = re.compile(r"^[ \t]*:(?P<name>[\w-]+):[ \t]*(?P<value>.*)$")
_IMAGES = ("image/png", "image/jpeg", "image/svg+xml", "image/gif")
_SUFFIX = {"image/png": "png", "image/jpeg": "jpg", "image/svg+xml": "svg", "image/gif": "gif"}


class GlueError(ValueError):
    """A glue reference the notebook cannot resolve."""


@dataclass(frozen=True)
class Pasted:
    """One glue reference replaced: which, how, and the text put in its place."""

    key: str
    kind: str          # "text", "md", "figure", "math"
    text: str


def glued(nb: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{key: mime bundle}`` of every value glued in the notebook's outputs."""
    out: dict[str, dict[str, Any]] = {}
    for cell in nb.get("cells", []):
        for o in cell.get("outputs", []):
            meta = o.get("metadata", {}).get("scrapbook")
            if not meta:
                continue
            prefix = len(meta.get("mime_prefix", ""))
            out[meta["name"]] = {k[prefix:]: v for k, v in o.get("data", {}).items()}
    return out


def _text(value: Any) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def _lookup(values: dict[str, dict[str, Any]], key: str, mime: str | None = None,
            where: str = "") -> dict[str, Any]:
    if "::" in key:
        raise GlueError(f"{where}: {key!r} refers to another notebook's glue")
    if key not in values:
        raise GlueError(f"{where}: nothing glued under {key!r}")
    if mime is not None and mime not in values[key]:
        raise GlueError(f"{where}: {key!r} has no {mime} value")
    return values[key]


def _role(m: re.Match, values, where: str, pasted: list[Pasted]) -> str:
    from myst_nb.core.variables import format_plain_text

    kind, body = m["kind"] or "any", m["body"]
    if kind == "text":
        key, _, fmt = body.rpartition(":") if ":" in body else (body, "", "s")
        data = _lookup(values, key, "text/plain", where)
        text = format_plain_text(_text(data["text/plain"]), fmt)
    elif kind in ("md", "any"):
        key = body.rsplit(":", 1)[0] if kind == "md" else body
        data = _lookup(values, key, None, where)
        mime = "text/markdown" if "text/markdown" in data else "text/plain"
        text = _text(data[mime])
        kind = "md" if mime == "text/markdown" else "text"
    else:
        raise GlueError(f"{where}: unknown glue role {{glue:{kind}}}")
    pasted.append(Pasted(key, kind, text))
    return text


def _block(m: re.Match, values, where: str, pasted: list[Pasted],
           attachments: dict[str, Any]) -> str:
    kind, key, indent = m["kind"] or "any", m["key"], m["indent"]
    lines = m["body"].splitlines()
    options = {}
    while lines and (opt := _OPTION.match(lines[0])):
        options[opt["name"]] = opt["value"].strip()
        lines.pop(0)
    caption = " ".join(x.strip() for x in lines if x.strip())
    data = _lookup(values, key, None, where)
    if kind in ("md", "any") and "text/markdown" in data:
        text = _text(data["text/markdown"]).strip("\n")
        kind = "md"
    elif kind in ("figure", "any") and (mime := next((x for x in _IMAGES if x in data), None)):
        name = f"{key}.{_SUFFIX[mime]}"
        attachments[name] = {mime: _text(data[mime])}
        alt = options.get("alt") or key
        text = f"![{alt}](attachment:{name})"
        if caption:
            text += f"\n\n*{caption}*"
        kind = "figure"
    elif kind == "math" and "text/latex" in data:
        text = "$$\n" + _text(data["text/latex"]).strip().strip("$").strip() + "\n$$"
    else:
        raise GlueError(f"{where}: {{glue:{kind}}} {key!r} has no value of that kind "
                        f"({', '.join(sorted(data))})")
    pasted.append(Pasted(key, kind, text))
    return "\n".join(indent + line if line else line for line in text.split("\n"))


def readable(nb: dict[str, Any], where: str = "notebook") -> tuple[dict[str, Any], list[Pasted]]:
    """A copy of ``nb`` (nbformat 4 JSON) with every glue reference replaced and the note
    cell first; and the list of what was pasted, in order.  Raises :class:`GlueError`.

    >>> nb = {"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [
    ...     {"cell_type": "code", "id": "a", "metadata": {}, "execution_count": 1,
    ...      "source": "glue('w', 99.99999)", "outputs": [{"output_type": "display_data",
    ...      "metadata": {"scrapbook": {"name": "w", "mime_prefix": "x/"}},
    ...      "data": {"x/text/plain": "99.99999"}}]},
    ...     {"cell_type": "markdown", "id": "b", "metadata": {},
    ...      "source": "The weight is {glue:text}`w:.0f`."}]}
    >>> out, pasted = readable(nb)
    >>> out["cells"][2]["source"], pasted[0].text
    ('The weight is 100.', '100')
    """
    values = glued(nb)
    out = copy.deepcopy(nb)
    pasted: list[Pasted] = []
    for n, cell in enumerate(out.get("cells", [])):
        if cell.get("cell_type") != "markdown":
            continue
        here = f"{where}, cell {n}"
        source = _text(cell.get("source", ""))
        attachments = dict(cell.get("attachments", {}))
        source = _BLOCK.sub(partial(_block, values=values, where=here, pasted=pasted,
                                    attachments=attachments), source)
        source = _ROLE.sub(partial(_role, values=values, where=here, pasted=pasted), source)
        cell["source"] = source
        if attachments:
            cell["attachments"] = attachments
    out["cells"].insert(0, {"cell_type": "markdown", "id": NOTE_ID, "metadata": {},
                            "source": NOTE})
    return out, pasted


def leftover(nb: dict[str, Any]) -> list[str]:
    """Every ``{glue…}`` markup still in the notebook's markdown cells (empty: readable)."""
    return [m.group(0) for cell in nb.get("cells", []) if cell.get("cell_type") == "markdown"
            for m in re.finditer(r"\{glue[^}]*\}[^\n]{0,40}", _text(cell.get("source", "")))]


def downloads(site: Path) -> Iterator[Path]:
    """The site's downloadable notebooks (``_sources/**/*.ipynb``)."""
    yield from sorted((site / "_sources").rglob("*.ipynb"))


def make_readable(site: Path) -> dict[str, list[Pasted]]:
    """Rewrite every downloadable notebook of ``site`` in place; ``{relative path: pasted}``."""
    import json

    done = {}
    for path in downloads(site):
        rel = path.relative_to(site).as_posix()
        nb, pasted = readable(json.loads(path.read_text(encoding="utf-8")), rel)
        path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        done[rel] = pasted
    return done
