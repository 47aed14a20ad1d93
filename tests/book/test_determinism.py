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

import ast
import base64
import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import yaml

from course.book import figures
from course.book.build import CACHE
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


def test_each_figure_a_chapter_glued_equals_a_second_rendering(tmp_path):
    """The PNG a chapter glued equals a fresh `make figures` rendering, byte for byte."""
    glued = _glued_images()
    shown = _shown_figures()
    assert shown and shown <= set(glued), f"shown but not glued: {sorted(shown - set(glued))}"
    subprocess.run([sys.executable, "-m", "course.book.figures", "--out", str(tmp_path),
                    "--only", *sorted(shown)], check=True, cwd=ROOT, capture_output=True,
                   env=dict(os.environ, MPLBACKEND="Agg"))
    differ = [name for name in sorted(shown)
              if hashlib.sha256((tmp_path / f"{name}.png").read_bytes()).digest()
              != hashlib.sha256(glued[name]).digest()]
    assert not differ, f"figures that differ between two renderings: {differ}"


@pytest.mark.slow
def test_a_second_sphinx_pass_writes_identical_chapter_pages(tmp_path):
    """The same executed notebooks, built again into another folder: the same bytes."""
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    config.setdefault("execute", {})["cache"] = str(CACHE)       # read the build's cache
    config["bibtex_bibfiles"] = [str(ROOT / f) for f in config["bibtex_bibfiles"]]
    (tmp_path / "_config.yml").write_text(yaml.safe_dump(config))
    jb = Path(sys.executable).parent / "jb"
    proc = subprocess.run([str(jb), "build", str(ROOT), "--config", str(tmp_path / "_config.yml"),
                           "--path-output", str(tmp_path / "out"), "--builder", "html"],
                          cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "Executing notebook" not in proc.stdout, "the second pass executed a notebook"
    again = tmp_path / "out" / "_build" / "html"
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


RUNNER = r"""
import json, sys, jupytext, nbclient
nb = jupytext.read(sys.argv[1])
nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                        resources={"metadata": {"path": sys.argv[2]}}).execute()
for cell in nb.cells:
    for out in cell.get("outputs", []):
        if out.get("metadata", {}).get("scrapbook", {}).get("name") == "__ledger__":
            print(out["data"]["application/papermill.record/text/plain"])
"""


@pytest.mark.slow
@pytest.mark.parametrize("chapter", ["ch0"])
def test_re_executing_a_chapter_reproduces_its_ledger(ledgers, chapter):
    """Executing the chapter again gives every non-measured number bit for bit."""
    led = ledgers[chapter]
    src = ROOT / f"{led['docname']}.md"
    proc = subprocess.run([sys.executable, "-c", RUNNER, str(src), str(src.parent)],
                          capture_output=True, text=True, cwd=ROOT, check=True,
                          env=dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1",
                                   OPENBLAS_NUM_THREADS="1"))
    again = json.loads(ast.literal_eval(proc.stdout.strip().splitlines()[-1]))
    first = {e["key"]: e for e in led["entries"]}
    second = {e["key"]: e for e in again["entries"]}
    assert first.keys() == second.keys()
    differ = [k for k, e in first.items()
              if e["status"] != "measured" and e["computed"] != second[k]["computed"]]
    assert not differ, f"values that changed between executions: {differ}"
