"""Two builds give identical numbers, identical figures and identical pages.

* Every figure a chapter shows was rendered by the chapter during the build;
  rendering it again with ``python -m course.book.figures`` (a separate
  process, the ``make figures`` path) gives the same bytes -- one renderer,
  deterministic -- and every registered figure is shown by some chapter.
* A second Sphinx pass over the same executed notebooks writes the same HTML
  for every chapter (no build date, no random ids; only the cache-busting
  ``?v=`` of a stylesheet link, present in rebuilds and absent in clean
  builds, is ignored).
* Executing a chapter again reproduces every non-measured ledger number.
"""

from __future__ import annotations

import base64
import hashlib
import os
import re
import sys
from pathlib import Path

import nbformat
import pytest
import reexecute
import yaml
from background import Command, Job

from course.book import figures
from course.book.build import CACHE, JB
from course.paths import BOOK, HTML, ROOT

CHAPTERS = sorted(BOOK.glob("ch*.md"))


def _glued_images() -> dict[str, bytes]:
    """Figure name -> PNG bytes glued by the chapters in the build (their executed notebooks)."""
    out = {}
    for src in CHAPTERS:
        nb = nbformat.read(HTML / "_sources" / "book" / f"{src.stem}.ipynb", as_version=4)
        for cell in nb.cells:
            for o in cell.get("outputs", []):
                name = o.get("metadata", {}).get("scrapbook", {}).get("name")
                png = o.get("data", {}).get("application/papermill.record/image/png")
                if name and png:
                    out[name] = base64.b64decode(png)
    return out


def _shown_figures() -> set[str]:
    return {m for src in CHAPTERS
            for m in re.findall(r"^```\{glue:figure\}\s+(\S+)", src.read_text(), re.M)}


def test_every_registered_figure_is_shown_by_a_chapter():
    orphans = sorted(set(figures.load_all()) - _shown_figures())
    assert not orphans, f"figures no chapter shows: {orphans}"


def _render_again(scratch: Path) -> Command:
    return Command([sys.executable, "-m", "course.book.figures", "--out", str(scratch),
                    "--only", *sorted(_shown_figures())], cwd=ROOT,
                   env=dict(os.environ, MPLBACKEND="Agg"))


RENDER_AGAIN = Job("render every shown figure again", _render_again, weight=15)


@pytest.mark.background(RENDER_AGAIN.name)
def test_each_figure_a_chapter_glued_equals_a_second_rendering():
    """The PNG a chapter glued equals a fresh `make figures` rendering, byte for byte."""
    glued = _glued_images()
    shown = _shown_figures()
    assert shown and shown <= set(glued), f"shown but not glued: {sorted(shown - set(glued))}"
    done = RENDER_AGAIN.result()
    assert done.returncode == 0, done.stderr[-3000:]
    differ = [name for name in sorted(shown)
              if hashlib.sha256((done.scratch / f"{name}.png").read_bytes()).digest()
              != hashlib.sha256(glued[name]).digest()]
    assert not differ, f"figures that differ between two renderings: {differ}"


def _second_pass(scratch: Path) -> Command:
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    config.setdefault("execute", {})["cache"] = str(CACHE)       # read the build's cache
    config["bibtex_bibfiles"] = [str(ROOT / f) for f in config["bibtex_bibfiles"]]
    (scratch / "_config.yml").write_text(yaml.safe_dump(config))
    return Command([*JB, "build", str(ROOT), "--config", str(scratch / "_config.yml"),
                    "--path-output", str(scratch / "out"), "--builder", "html"],
                   cwd=ROOT, env=dict(os.environ, MPLBACKEND="Agg"))


SECOND_PASS = Job("a second Sphinx pass", _second_pass, weight=20)


@pytest.mark.slow
@pytest.mark.background(SECOND_PASS.name)
def test_a_second_sphinx_pass_writes_identical_chapter_pages():
    """The same executed notebooks, built again into another folder: the same bytes."""
    done = SECOND_PASS.result()
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "Executing notebook" not in done.stdout, "the second pass executed a notebook"
    again = done.scratch / "out" / "_build" / "html"
    pages = [f"book/{src.stem}.html" for src in CHAPTERS] + ["book/errata.html",
                                                            "book/ledger.html"]
    differ = [p for p in pages if _page(HTML / p) != _page(again / p)]
    assert not differ, f"pages that differ between two builds: {differ}"


# Sphinx appends ``?v=<checksum>`` to a stylesheet link only when the file is already in
# the output folder as the page is written: present in a rebuild, absent in a clean build.
# It names the same file either way, so it is not part of what the page says.
ASSET_CHECKSUM = re.compile(rb'(\.(?:css|js))\?v=[0-9a-f]{8}"')


def _page(path: Path) -> bytes:
    return ASSET_CHECKSUM.sub(rb'\1"', path.read_bytes())


CH0_AGAIN = reexecute.job("ch0_lying_filter", weight=11)


@pytest.mark.slow
@pytest.mark.background(CH0_AGAIN.name)
def test_re_executing_chapter_0_reproduces_its_ledger(ledgers):
    """Executing the chapter again gives every non-measured number bit for bit."""
    differ = reexecute.changed(ledgers["ch0"], reexecute.ledger(CH0_AGAIN.result()))
    assert not differ, f"values that changed between executions: {differ}"
