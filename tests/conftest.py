"""Shared fixtures for the project's own test suite, and a loud summary of what was skipped.

Tests that need a system tool the machine lacks skip rather than fail (the
grader's tests without bubblewrap, the browser tests without Chromium).  A
green run that skipped them has not tested the sandbox or the pages, so the
summary says so in capitals, with the command that installs the tool.
"""

from __future__ import annotations

import json
import os
import re

import pytest

pytest_plugins = ("background",)

os.environ.setdefault("MPLBACKEND", "Agg")

from course.paths import LEDGER_DIR, ROOT  # noqa: E402

# (tool, pattern in a skip reason, what is then untested, how to install it)
SYSTEM_TOOLS = (
    ("bubblewrap", re.compile(r"bubblewrap|\bbwrap\b|no sandbox", re.I),
     "the grader's sandbox was NOT tested", "apt-get install -y bubblewrap"),
    ("chromium", re.compile(r"chromium|playwright browser", re.I),
     "the built pages were NOT checked in a browser", "apt-get install -y chromium"),
)


# Tests that grade submissions in sandboxes.  `make test` spreads the suite over the cores
# (pytest-xdist, --dist loadgroup); these all go to one worker, in file order, so a
# submission's wall-clock budget never meets more concurrent grading than in a serial run
# (the grader's tests use budgets of a few seconds, and a batch already runs several
# sandboxes at once), and the module-scoped batches are graded once, not once per worker.
SANDBOX_TESTS = ("tests/grader/", "tests/release/test_gradescope.py")


#: What the contributors' fast tier (``make check``, ``pytest --fast``) leaves out: the
#: sandbox corpora and the browser by path, and by marker whatever needs the built book
#: (``book``: a test that asks for the ledgers is marked so below), drives a browser, runs a
#: long subprocess (``background``) or is ``slow``.  ``make test`` runs everything.
FAST_TIER_SKIPS_PATHS = SANDBOX_TESTS + ("tests/browser/",)
FAST_TIER_SKIPS_MARKS = ("book", "browser", "background", "slow")
BOOK_FIXTURES = {"ledgers", "printed"}


def pytest_addoption(parser):
    parser.addoption("--fast", action="store_true",
                     help="the contributors' tier (make check): no sandbox, no browser, no "
                          "built book, nothing slow")


def _rel(item) -> str | None:
    try:
        return item.path.relative_to(ROOT).as_posix()
    except ValueError:
        return None


def _mark_book_tests(items):
    """A test that reads the ledgers needs the built book: say so with its marker."""
    for item in items:
        if BOOK_FIXTURES & set(getattr(item, "fixturenames", ())) \
                and not item.get_closest_marker("book"):
            item.add_marker(pytest.mark.book)


def _fast_tier(config, items):
    keep, drop = [], []
    for item in items:
        rel = _rel(item) or ""
        slow = rel.startswith(FAST_TIER_SKIPS_PATHS) or any(
            item.get_closest_marker(m) for m in FAST_TIER_SKIPS_MARKS)
        (drop if slow else keep).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


@pytest.hookimpl(tryfirst=True)                 # before xdist reads the groups
def pytest_collection_modifyitems(config, items):
    _mark_book_tests(items)
    if config.getoption("--fast"):
        _fast_tier(config, items)
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        try:
            rel = item.path.relative_to(ROOT).as_posix()
        except ValueError:
            continue
        if rel.startswith(SANDBOX_TESTS) and not item.get_closest_marker("xdist_group"):
            item.add_marker(pytest.mark.xdist_group("sandbox"))


def _skip_reason(report) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def skipped_for_tools(skipped_reports) -> dict[str, int]:
    """How many skipped tests each missing system tool accounts for."""
    counts = {}
    for report in skipped_reports:
        reason = _skip_reason(report)
        for tool, pattern, _, _ in SYSTEM_TOOLS:
            if pattern.search(reason):
                counts[tool] = counts.get(tool, 0) + 1
                break
    return counts


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    counts = skipped_for_tools(terminalreporter.stats.get("skipped", []))
    for tool, _, untested, install in SYSTEM_TOOLS:
        n = counts.get(tool, 0)
        if n:
            terminalreporter.write_sep("!", f"{n} TESTS SKIPPED: {tool.upper()} IS MISSING",
                                       red=True, bold=True)
            terminalreporter.write_line(f"{untested}; install it with `{install}` "
                                        "(.ci/run does) and run the tests again.", red=True)


def _load_ledgers():
    if not LEDGER_DIR.exists():
        return {}
    return {p.stem: json.loads(p.read_text()) for p in sorted(LEDGER_DIR.glob("*.json"))}


@pytest.fixture(scope="session")
def ledgers():
    """The ledgers written by the last book build (``make test`` builds first)."""
    data = _load_ledgers()
    if not data:
        pytest.fail(f"no ledgers in {LEDGER_DIR}: run `make book` (make test does)")
    return data


@pytest.fixture(scope="session")
def printed(ledgers):
    """``printed[chapter][key]`` -> the value the lesson printed, as a float.

    Tests of the reference code compare against these: they are the lesson's
    numbers, not the implementation's own output.
    """
    out = {}
    for chapter, ledger in ledgers.items():
        out[chapter] = {e["key"]: e["printed_value"] for e in ledger["entries"]
                        if e["printed_value"] is not None}
    return out


@pytest.fixture(scope="session")
def root():
    return ROOT
