"""The chapters at a 1280-px window: no display maths or table wider than its column.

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
from browsing import wait_for_mathjax

from course.paths import BOOK

pytestmark = pytest.mark.browser

PAGES = [f"book/{p.stem}.html" for p in sorted(BOOK.glob("ch*.md"))] + \
        ["book/ledger.html", "book/errata.html"]

# Every display formula (MathJax CHTML in a Sphinx math block) and every table,
# measured against its own box (clipped: it scrolls) and the article column (spills).
MEASURE = r"""
() => {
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
  document.querySelectorAll('table').forEach(t => {
    const box = t.closest('.pst-scrollable-table-container, .table-wrapper') || t.parentElement;
    check('table', box, t);
  });
  return out;
}
"""


@pytest.mark.parametrize("path", PAGES)
def test_maths_and_tables_fit_the_column_at_1280px(watched, path):
    page = watched(path)
    wait_for_mathjax(page.page)
    if path.startswith("book/ch"):
        assert page.page.locator("mjx-container").count() > 0, \
            "MathJax typeset nothing: the maths did not render"
    offenders = page.page.evaluate(MEASURE)
    page.check()                              # a console error or failed request fails now
    if offenders:
        lines = [f"{o['kind']} in '{o['section']}' {o['how']}: {o['width']} px in "
                 f"{o['visible']} px ({o['text']!r})" for o in offenders]
        pytest.fail(f"{len(offenders)} element(s) overflow at 1280 px on {path}:\n"
                    + "\n".join(lines))
