"""The built site: offline, downloadable notebooks, prose that matches the ledger."""

from __future__ import annotations

import re

import nbformat
import pytest

from course.paths import HTML, ROOT

PAGES = sorted(HTML.rglob("*.html")) if HTML.exists() else []
pytestmark = pytest.mark.book      # every test here reads _build/html

RESOURCE = re.compile(r"<(script|link|img|iframe|source)\b[^>]*\b(src|href)=\"([^\"]+)\"", re.I)


def test_the_site_was_built():
    assert (HTML / "index.html").exists(), "run `make book` first (make test does)"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(HTML)))
def test_no_page_loads_anything_from_the_network(page):
    """Every script, stylesheet and image a page loads is served by the site itself."""
    html = page.read_text(encoding="utf8")
    remote = [m.group(3) for m in RESOURCE.finditer(html)
              if re.match(r"(https?:)?//", m.group(3))]
    assert not remote, f"{page.name} loads {remote}"
    assert "unpkg.com" not in html and "cdn.jsdelivr" not in html


def test_static_assets_do_not_pull_fonts_or_scripts_from_a_cdn():
    bad = []
    for f in (HTML / "_static").rglob("*"):
        if f.suffix in (".css", ".js") and "mathjax" not in f.parts:
            text = f.read_text(encoding="utf8", errors="ignore")
            if re.search(r"@import\s+url\(\s*['\"]?https?://|fonts\.googleapis", text):
                bad.append(str(f.relative_to(HTML)))
    assert not bad, bad


def test_mathjax_is_served_locally():
    assert (HTML / "_static" / "mathjax" / "tex-chtml.js").exists()
    assert (HTML / "_static" / "mathjax" / "output" / "chtml" / "fonts").is_dir()
    html = (HTML / "book" / "ch0_lying_filter.html").read_text()
    assert '_static/mathjax/tex-chtml.js' in html


def _notebook_pages():
    return [p for p in sorted((ROOT / "book").rglob("*.md"))
            if p.read_text().startswith("---\njupytext:")]


@pytest.mark.parametrize("src", _notebook_pages(), ids=lambda p: p.name)
def test_each_chapter_offers_its_notebook(src):
    """The page's download menu links an .ipynb that is a valid, executed notebook."""
    rel = src.relative_to(ROOT).with_suffix("")
    ipynb = HTML / "_sources" / rel.with_suffix(".ipynb")
    assert ipynb.exists(), ipynb
    nb = nbformat.read(ipynb, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code), "the notebook was not executed"
    page = (HTML / rel.with_suffix(".html")).read_text()
    assert f"_sources/{rel.as_posix()}.ipynb" in page


@pytest.mark.parametrize("src", _notebook_pages(), ids=lambda p: p.name)
def test_no_cell_wrote_to_stderr(src):
    rel = src.relative_to(ROOT).with_suffix("")
    page = (HTML / rel.with_suffix(".html")).read_text()
    assert "output stderr" not in page


GLUE = re.compile(r"\{glue:text\}`([A-Za-z0-9_]+):([^`]+)`")


def test_pasted_numbers_are_the_ledger_values(ledgers):
    """Each {glue:text}`key:fmt` in a chapter renders format(ledger value, fmt) on the page."""
    for cid, led in ledgers.items():
        values = {e["key"]: e["computed"] for e in led["entries"]}
        src = (ROOT / f"{led['docname']}.md").read_text()
        page = (HTML / f"{led['docname']}.html").read_text()
        pasted = re.findall(r'<span class="pasted-text">([^<]*)</span>', page)
        for key, spec in GLUE.findall(src):
            expected = format(values[key], spec)
            assert expected in pasted, f"{cid}:{key} should render as {expected!r}"
