"""The bundle's downloadable notebooks read correctly in plain Jupyter: no glue markup
left, the glued values in its place (as the book's pages show them), and a first cell
saying that re-running them needs the instructor repository."""

from __future__ import annotations

import base64
import html
import json
import re
from collections import Counter

import nbformat
import pytest

from course.paths import HTML
from course.release import bundle, notebooks

PNG = base64.b64encode(b"\x89PNG\r\n\x1a\nnot really an image").decode()


def _glue(name, data, cell_id):
    """A code cell as myst-nb's ``glue(name, value, display=False)`` leaves it."""
    prefix = "application/papermill.record/"
    return {"cell_type": "code", "id": cell_id, "metadata": {}, "execution_count": 1,
            "source": f"glue({name!r}, ...)", "outputs": [{
                "output_type": "display_data", "data": {prefix + k: v for k, v in data.items()},
                "metadata": {"scrapbook": {"name": name, "mime_prefix": prefix}}}]}


def _notebook(*markdown):
    cells = [
        _glue("w0", {"text/plain": "99.99999999999999"}, "g1"),
        _glue("kernel", {"text/plain": "'Huber'"}, "g2"),
        _glue("tbl", {"text/plain": "<IPython.core.display.Markdown object>",
                      "text/markdown": "| a | b |\n|--:|--:|\n| 1 | 2 |"}, "g3"),
        _glue("fig-x", {"text/plain": "<Figure>", "image/png": PNG}, "g4"),
    ]
    cells += [{"cell_type": "markdown", "id": f"m{i}", "metadata": {}, "source": s}
              for i, s in enumerate(markdown)]
    return {"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": cells}


def test_every_kind_of_glue_is_replaced_by_its_value():
    nb = _notebook(
        "The weight is {glue:text}`w0:.0f`, {glue:text}`w0:.2e` in full; kernel "
        "{glue:text}`kernel`.",
        "````{exercise}\n:label: ex\n\n```{glue:md} tbl\n:format: myst\n```\n\n"
        "```{glue:figure} fig-x\n:name: fig-x\n\nThe caption,\non two lines.\n```\n````\n")
    out, pasted = notebooks.readable(nb)
    nbformat.validate(nbformat.from_dict(out))
    note, *_, text, block = out["cells"]
    assert note["source"] == notebooks.NOTE and "instructor repository" in note["source"]
    # formatted by hand: 99.99999999999999 to 0 places and in e-notation; a str unquoted
    assert text["source"] == "The weight is 100, 1.00e+02 in full; kernel Huber."
    assert "| a | b |\n|--:|--:|\n| 1 | 2 |" in block["source"]
    assert "![fig-x](attachment:fig-x.png)\n\n*The caption, on two lines.*" in block["source"]
    assert block["source"].startswith("````{exercise}") and block["source"].endswith("````\n")
    assert block["attachments"] == {"fig-x.png": {"image/png": PNG}}
    assert [(p.key, p.kind) for p in pasted] == [("w0", "text"), ("w0", "text"),
                                                  ("kernel", "text"), ("tbl", "md"),
                                                  ("fig-x", "figure")]
    assert notebooks.leftover(out) == [] and notebooks.leftover(nb) != []
    assert nb["cells"][-1]["source"].startswith("````{exercise}")      # the input is untouched


def test_an_unknown_key_is_an_error_not_left_in_the_text():
    with pytest.raises(notebooks.GlueError, match="nothing glued under 'nope'"):
        notebooks.readable(_notebook("Value {glue:text}`nope:.2f`."))
    with pytest.raises(notebooks.GlueError, match="no value of that kind"):
        notebooks.readable(_notebook("```{glue:figure} w0\n```\n"))


# ---- the real site -------------------------------------------------------------------

@pytest.fixture(scope="module")
def student(tmp_path_factory):
    if not (HTML / "index.html").exists():
        pytest.skip("the book is not built (make test builds it)")
    return bundle.assemble(tmp_path_factory.mktemp("release"), site=HTML)


def test_the_bundle_offers_the_chapters_notebooks(student):
    found = sorted(p.name for p in notebooks.downloads(student / "site"))
    assert {f"ch{i}" for i in range(6)} <= {n.split("_")[0] for n in found}


def test_no_glue_markup_is_left_and_the_note_comes_first(student):
    for path in notebooks.downloads(student / "site"):
        nb = json.loads(path.read_text())
        nbformat.validate(nbformat.from_dict(nb))
        assert notebooks.leftover(nb) == [], path.name
        assert nb["cells"][0]["source"] == notebooks.NOTE
        assert sum(c["source"] == notebooks.NOTE for c in nb["cells"]) == 1
        outputs = [o for c in nb["cells"] if c["cell_type"] == "code" for o in c["outputs"]]
        assert outputs, f"{path.name} carries no outputs"


_PASTED = re.compile(r'<span class="pasted-text">(.*?)</span>', re.S)
_MYST_COMMENT = re.compile(r"^%.*\n?", re.M)


def test_the_pasted_numbers_are_the_ones_the_pages_show(student):
    """The text values pasted into a notebook are exactly those myst-nb pasted into the
    page built from it (the page's ``pasted-text`` spans, counted with multiplicity).

    A markdown line starting with ``%`` is a comment to MyST, so the page drops it (and
    any value on it) while plain Jupyter shows it: such lines are dropped here before
    the comparison.
    """
    for path in notebooks.downloads(student / "site"):
        original = json.loads((HTML / path.relative_to(student / "site")).read_text())
        for cell in original["cells"]:
            if cell["cell_type"] == "markdown":
                cell["source"] = _MYST_COMMENT.sub("", "".join(cell["source"]))
        _, pasted = notebooks.readable(original)
        page = HTML / path.relative_to(student / "site" / "_sources").with_suffix(".html")
        shown = Counter(html.unescape(s) for s in _PASTED.findall(page.read_text()))
        ours = Counter(p.text for p in pasted if p.kind == "text")
        assert sum(ours.values()) > 0 or "drills" in path.name
        assert ours == shown, f"{page.name}: ours only {ours - shown}, page only {shown - ours}"


def test_the_module_example_holds():
    import doctest
    result = doctest.testmod(notebooks)
    assert result.attempted > 0 and result.failed == 0
