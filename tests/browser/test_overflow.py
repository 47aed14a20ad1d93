"""The chapters at 1280 px: no display maths, inline maths or table wider than its column;
and at 390 px no inline maths cut off.

A formula or table that does not fit is either clipped (its box scrolls, and a
reader on paper or a phone never sees the end) or spills past the text
column.  Each page is loaded in headless Chromium from the built site, its
maths typeset by the site's own MathJax, and every display formula and table
measured.  The page must also load cleanly: any console error, page error or
failed request fails the test outright (the ``watched`` fixture).

Every chapter, the ledger and the errata page must fit; a failure lists each
offender with its section, its width and the start of its text.
"""

from __future__ import annotations

import pytest
from browsing import open_context, wait_for_mathjax

from course.paths import BOOK

pytestmark = pytest.mark.browser

PAGES = [f"book/{p.stem}.html" for p in sorted(BOOK.glob("ch*.md"))] + \
        ["book/ledger.html", "book/errata.html"]

# Every display formula (MathJax CHTML in a Sphinx math block) and every table,
# measured against its own box (clipped: it scrolls) and the article column (spills).
MEASURE = r"""
(phone) => {
  const column = document.querySelector('article.bd-article, main, body');
  const right = column.getBoundingClientRect().right + 1;
  const where = el => {
    let h = null;
    for (let n = el; n && !h; n = n.previousElementSibling || n.parentElement) {
      if (/^H[1-6]$/.test(n.tagName)) h = n;
    }
    return h ? h.textContent.replace(/[#¶]/g, '').trim().slice(0, 60) : '(top)';
  };
  const out = [];
  const check = (kind, box, content) => {
    const clipped = box.scrollWidth > box.clientWidth + 1;
    const r = content.getBoundingClientRect();
    const spills = r.right > right;
    if (clipped || spills) {
      out.push({kind, section: where(box), width: Math.round(content.scrollWidth),
                visible: Math.round(box.clientWidth), how: clipped ? 'clipped' : 'spills',
                text: content.textContent.replace(/\s+/g, ' ').trim().slice(0, 50)});
    }
  };
  document.querySelectorAll('mjx-container[display="true"]').forEach(mjx => {
    const div = mjx.closest('div.math') || mjx.parentElement;
    check('display maths', mjx.scrollWidth > mjx.clientWidth + 1 ? mjx : div, mjx);
  });
  // inline maths (course.js, course.css): at a desktop width a formula fits its line; on a
  // phone one wider than its line may scroll inside it, but is never clipped out of reach
  // and never pushes past the column
  const BLOCK = 'p, li, dd, dt, td, th, blockquote, figcaption, div, section, article';
  document.querySelectorAll('article span.math > mjx-container:not([display="true"])')
    .forEach(mjx => {
      const box = mjx.parentElement;
      const block = box.parentElement.closest(BLOCK);
      if (!block || !block.clientWidth) return;            // in a closed dropdown
      if (box.closest('table')) return;      // a table is judged whole (below); on a phone
                                             // it scrolls in its own box, by design
      const wide = mjx.getBoundingClientRect().width > block.clientWidth + 1;
      const ox = getComputedStyle(box).overflowX;
      const scrolls = ox === 'auto' || ox === 'scroll';
      // clipped: the formula is wider than a box that hides what overflows (scrollWidth
      // would count MathJax's off-screen assistive copy, so the boxes are compared)
      const cut = (ox === 'hidden' || ox === 'clip')
        && mjx.getBoundingClientRect().width > box.clientWidth + 1;
      const spills = box.getBoundingClientRect().right > right;
      const how = cut ? 'cut off' : spills ? 'spills'
        : (wide && !phone) ? 'is wider than its line' : (wide && !scrolls) ? 'does not scroll'
        : null;
      if (how) {
        out.push({kind: 'inline maths', section: where(box), how,
                  width: Math.round(mjx.getBoundingClientRect().width),
                  visible: Math.round(block.clientWidth),
                  text: mjx.textContent.replace(/\s+/g, ' ').trim().slice(0, 50)});
      }
    });
  document.querySelectorAll('table').forEach(t => {
    const box = t.closest('.pst-scrollable-table-container, .table-wrapper') || t.parentElement;
    check('table', box, t);
  });
  return out;
}
"""


def _report(offenders, width, path):
    if offenders:
        lines = [f"{o['kind']} in '{o['section']}' {o['how']}: {o['width']} px in "
                 f"{o['visible']} px ({o['text']!r})" for o in offenders]
        pytest.fail(f"{len(offenders)} element(s) overflow at {width} px on {path}:\n"
                    + "\n".join(lines))


def _measured(page, phone):
    wait_for_mathjax(page)
    page.wait_for_function("() => document.documentElement.dataset.mathMeasured === 'yes'",
                           timeout=30_000)
    return page.evaluate(MEASURE, phone)


@pytest.mark.parametrize("path", PAGES)
def test_maths_and_tables_fit_the_column_at_1280px(watched, path):
    page = watched(path)
    offenders = _measured(page.page, False)
    if path.startswith("book/ch"):
        assert page.page.locator("mjx-container").count() > 0, \
            "MathJax typeset nothing: the maths did not render"
    page.check()                              # a console error or failed request fails now
    _report(offenders, 1280, path)


PHONE = {"width": 390, "height": 844}


@pytest.mark.parametrize("path", [p for p in PAGES if p.startswith("book/ch")])
def test_inline_maths_is_never_cut_off_on_a_phone(browser, site_url, path):
    """At 390 px a long inline formula may scroll inside its line (course.js marks it); it
    may not be clipped out of reach or push past the column.  (Display maths and tables on
    a phone scroll in their own boxes, by design: not judged here.)"""
    context, page = open_context(browser, viewport=PHONE)
    try:
        page.page.goto(f"{site_url}/{path}", wait_until="load")
        offenders = [o for o in _measured(page.page, True) if o["kind"] == "inline maths"]
        page.check()
    finally:
        context.close()
    _report(offenders, 390, path)
