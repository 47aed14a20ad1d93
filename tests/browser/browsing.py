"""Shared browser-test machinery: the built site served on 127.0.0.1, Debian's Chromium
driven by Playwright, and pages that fail the test on any console error or failed request.

Fixtures (registered by ``tests/browser/conftest.py``, usable by every test in this folder):

``site_url``   base URL of ``_build/html`` served by a thread on 127.0.0.1 (session)
``browser``    headless ``/usr/bin/chromium`` (session); skips, loudly, if it is missing
``watched``    ``watched(path)`` opens ``site_url/path`` (or a full URL) in a fresh
               1280 x 900 context and returns a :class:`Watched`; every console error,
               page error, failed request and HTTP error fails the test at teardown.
               ``watched(path, mathjax=False)`` loads the page with the site's MathJax
               served as an empty script (:func:`leave_out_mathjax`)

Helpers: :func:`open_context` (a fresh context and a :class:`Watched` page in it, for tests
that cannot use ``watched``), :func:`wait_for_mathjax` (the page's maths is typeset),
:func:`assert_typeset` (and something was), :func:`leave_out_mathjax`, ``SCREENSHOTS``.
"""

from __future__ import annotations

import functools
import http.server
import os
import threading

import pytest

from course.paths import BUILD, HTML

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# Headless on a machine with no network: no GPU, no sandbox (CI runs as root), and none
# of Chromium's own background traffic (refused by the closed network, noisily).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 1280, "height": 900}
SCREENSHOTS = BUILD / "screenshots"
# The site's MathJax (one script, ``_static/mathjax/tex-chtml.js?v=...``; it loads nothing
# else until it runs).  Typesetting a chapter is about 1.6 s of its 2.4 s load here.
MATHJAX = "**/_static/mathjax/tex-chtml.js*"
MATHJAX_LEFT_OUT = "/* MathJax left out by the browser tests: the maths stays TeX source */\n"


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="session")
def site_url():
    """The built site, served on 127.0.0.1 for the whole session."""
    if not (HTML / "index.html").exists():
        pytest.fail("no built site: run `make book` (make test does)")
    handler = functools.partial(_Quiet, directory=str(HTML))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


@pytest.fixture(scope="session")
def browser():
    """Headless Debian Chromium, driven by Playwright (never a downloaded browser)."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"chromium is not installed at {CHROMIUM} "
                    "(apt-get install -y chromium; .ci/run does)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Watched:
    """A page whose console errors, page errors and failed requests are recorded."""

    def __init__(self, page):
        self.page = page
        self.problems: list[str] = []
        page.on("console", self._console)
        page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: self.problems.append(
            f"request failed: {r.url} ({r.failure})"))
        page.on("response", lambda r: r.status >= 400 and self.problems.append(
            f"HTTP {r.status}: {r.url}"))

    def _console(self, msg):
        # Chromium asks every origin for /favicon.ico by itself; the site links no icon,
        # so that one 404 is the browser's guess, not a request the page made.
        if msg.type == "error" and not msg.location.get("url", "").endswith("/favicon.ico"):
            self.problems.append(f"console error: {msg.text} ({msg.location.get('url')})")

    def check(self):
        """Fail if anything went wrong on the page since the last check."""
        problems, self.problems = self.problems, []
        assert not problems, "\n".join(problems)


def leave_out_mathjax(context) -> None:
    """Serve the site's MathJax as an empty script to every page of ``context`` (http or
    file URLs): the page loads as it would, its maths left as TeX source.  For tests that
    do not look at the maths.  The route answers 200, so :class:`Watched` sees no failed
    request and no HTTP error."""
    context.route(MATHJAX, lambda route: route.fulfill(
        status=200, content_type="text/javascript", body=MATHJAX_LEFT_OUT))


def open_context(browser, *, mathjax: bool = True, **options):
    """A fresh context (``options`` as for ``browser.new_context``) and a :class:`Watched`
    page in it, MathJax left out unless ``mathjax``; the caller closes the context."""
    context = browser.new_context(**options)
    if not mathjax:
        leave_out_mathjax(context)
    return context, Watched(context.new_page())


@pytest.fixture
def watched(browser, site_url):
    """``watched(path)`` -> a loaded :class:`Watched` page; problems fail the test.
    ``mathjax=False``: the page's MathJax is left out (:func:`leave_out_mathjax`)."""
    opened = []

    def open_(path: str, wait_until: str = "load", mathjax: bool = True) -> Watched:
        context, w = open_context(browser, mathjax=mathjax, viewport=VIEWPORT)
        opened.append((context, w))
        url = path if "://" in path else f"{site_url}/{path.lstrip('/')}"
        w.page.goto(url, wait_until=wait_until)
        return w

    yield open_
    for context, w in opened:
        try:
            w.check()
        finally:
            context.close()


def wait_for_mathjax(page, timeout_ms: int = 60_000) -> None:
    """Wait until MathJax has typeset the page (a no-op on a page without maths)."""
    page.wait_for_function(
        "() => !document.querySelector('.math') || (window.MathJax && MathJax.startup"
        " && MathJax.startup.promise)", timeout=timeout_ms)
    page.evaluate("() => window.MathJax && MathJax.startup ? MathJax.startup.promise"
                  ".then(() => true) : true")


def assert_typeset(page, timeout_ms: int = 60_000) -> None:
    """Wait for MathJax (:func:`wait_for_mathjax`) and fail if it typeset nothing."""
    wait_for_mathjax(page, timeout_ms)
    assert page.locator("mjx-container").count() > 0, "MathJax typeset nothing"
