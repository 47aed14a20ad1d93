"""Browser-test harness for the simulations: a served site, Debian's Chromium, the DOM contract.

Fixtures (imported by ``conftest.py``): ``site_url`` serves ``_build/html``
on 127.0.0.1; ``browser`` is headless ``/usr/bin/chromium`` driven by
Playwright; ``sim_page(name)`` opens the chapter page that mounts simulation
``name`` and fails the test on any console error, page error, failed request
or HTTP error.  Helpers set parameters through the DOM, read every
``data-value`` back, and compare with ``python -m course.sims`` (the real
command line, run as a subprocess).
"""

from __future__ import annotations

import functools
import http.server
import json
import math
import os
import subprocess
import sys
import threading

import pytest

from course.paths import BUILD, HTML, ROOT
from course.sims.registry import SIMS

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# Headless on a machine with no network: no GPU, no sandbox (we run as root in
# CI), and none of Chromium's own background traffic (it would fail, noisily).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
SCREENSHOTS = BUILD / "screenshots"
REL = 1e-9          # relative tolerance for real-valued readouts (both sides are deterministic)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="session")
def site_url():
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
    from playwright.sync_api import sync_playwright

    if not os.path.exists(CHROMIUM):
        pytest.fail(f"{CHROMIUM} not found: `apt-get install chromium` (.ci/run does)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Watched:
    """A page whose console errors, page errors and failed requests are recorded."""

    def __init__(self, page):
        self.page = page
        self.problems = []
        page.on("console", self._console)
        page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: self.problems.append(
            f"request failed: {r.url} ({r.failure})"))
        page.on("response", lambda r: r.status >= 400 and self.problems.append(
            f"HTTP {r.status}: {r.url}"))

    def _console(self, msg):
        # Chromium asks every origin for /favicon.ico by itself; the site links no
        # icon, so that one 404 is the browser's guess, not a request the page made.
        if msg.type == "error" and not msg.location.get("url", "").endswith("/favicon.ico"):
            self.problems.append(f"console error: {msg.text} ({msg.location.get('url')})")

    def check(self):
        problems, self.problems = self.problems, []
        assert not problems, "\n".join(problems)


def page_url(base: str, name: str) -> str:
    return f"{base}/{SIMS[name].chapter}.html"


def open_sim(watched: Watched, url: str, name: str):
    """Load ``url`` and wait for simulation ``name`` to be mounted; returns its root locator."""
    watched.page.goto(url, wait_until="load")
    root = watched.page.locator(f'[data-sim="{name}"]')
    root.and_(watched.page.locator('[data-sim-state="ready"]')).wait_for(timeout=15_000)
    return root


@pytest.fixture
def sim_page(browser, site_url):
    """``sim_page(name)`` -> (Watched, root locator) on the chapter page; checked at teardown."""
    opened = []

    def open_(name, url=None):
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        w = Watched(context.new_page())
        opened.append((context, w))
        return w, open_sim(w, url or page_url(site_url, name), name)

    yield open_
    for context, w in opened:
        try:
            w.check()
        finally:
            context.close()


# ------------------------------------------------------------ the DOM contract
def set_params(root, params: dict) -> None:
    """Set each parameter through its native control, the way a reader would."""
    for key, value in params.items():
        control = root.locator(f'[data-param="{key}"]')
        tag = control.evaluate("e => e.tagName.toLowerCase()")
        if tag == "select":
            control.select_option(str(value))
        else:
            control.fill(str(value))              # input + change events, as typing/dragging
            control.dispatch_event("change")


def read_params(root, defaults: dict) -> dict:
    """The parameters the controls now show, typed like the model's defaults."""
    raw = root.evaluate("""r => Object.fromEntries([...r.querySelectorAll('[data-param]')]
                              .map(e => [e.dataset.param, e.value]))""")
    out = {}
    for key, value in raw.items():
        kind = type(defaults[key])
        out[key] = value if kind is str else kind(float(value))
    return out


def read_readouts(root) -> dict:
    """Every ``data-readout`` key -> its ``data-value`` string."""
    return root.evaluate("""r => Object.fromEntries([...r.querySelectorAll('[data-readout]')]
                              .map(e => [e.dataset.readout, e.dataset.value]))""")


@functools.cache
def _cli(name: str, params_json: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "course.sims", name, "--params", params_json],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def cli(name: str, params: dict) -> dict:
    """``python -m course.sims NAME --params JSON`` -> its readouts."""
    return json.loads(_cli(name, json.dumps(params, sort_keys=True)))["readouts"]


def as_dom(values: dict) -> dict:
    """Plain readout values written the way the DOM carries them (``None`` -> ``"null"``)."""
    return {k: "null" if v is None else v if isinstance(v, str) else repr(v)
            for k, v in values.items()}


def assert_readouts_match(dom: dict, expected: dict, where: str = "") -> None:
    """DOM ``data-value`` strings against the CLI's readouts: same keys; reals to ``REL``,
    strings and ``None`` (``"null"`` in the DOM) exactly."""
    assert set(dom) == set(expected), f"{where}: readout keys differ: {set(dom) ^ set(expected)}"
    bad = []
    for key, want in expected.items():
        got = dom[key]
        if want is None:
            ok = got == "null"
        elif isinstance(want, str):
            ok = got == want
        else:
            ok = got not in (None, "", "null") and math.isclose(float(got), want, rel_tol=REL,
                                                                abs_tol=0.0)
        if not ok:
            bad.append(f"{key}: page {got!r}, model {want!r}")
    assert not bad, f"{where}: " + "; ".join(bad)


def check_parity(root, name: str, params: dict) -> dict:
    """Set ``params`` through the DOM, then compare every readout with the CLI at the
    parameters the controls actually show (a range input snaps to its step)."""
    set_params(root, params)
    shown = read_params(root, SIMS[name].model().PARAMS)
    for key, value in params.items():
        if isinstance(value, float):
            assert math.isclose(shown[key], value, rel_tol=1e-12), f"{key} snapped to {shown[key]}"
        else:
            assert shown[key] == value, f"{key}: control shows {shown[key]!r}, set {value!r}"
    assert_readouts_match(read_readouts(root), cli(name, shown), f"{name} at {shown}")
    return shown
