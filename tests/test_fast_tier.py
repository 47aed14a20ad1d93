"""`make check` (pytest --fast) leaves out exactly what its help says: the sandbox, the
browser, the built book and the slow tests; and it still runs most of the suite."""

from __future__ import annotations

import subprocess
import sys

import pytest

from course.paths import ROOT


def _collected(*args: str) -> list[str]:
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                          "-p", "no:cacheprovider", *args],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return [line for line in out.stdout.splitlines() if "::" in line]


@pytest.mark.slow          # three collections of the whole suite
def test_the_fast_tier_leaves_out_the_sandbox_the_browser_and_the_book():
    everything = _collected()
    fast = _collected("--fast")
    assert set(fast) < set(everything)
    assert not [t for t in fast if t.startswith(("tests/grader/", "tests/browser/",
                                                   "tests/release/test_gradescope.py"))]
    book_only = _collected("-m", "book or browser or background or slow")
    assert not set(fast) & set(book_only)
    # a test that reads the ledgers is marked `book` by the conftest, so it is left out
    assert not [t for t in fast if t.startswith("tests/book/test_book_ledger.py")]
    assert len(fast) > len(everything) / 2, (len(fast), len(everything))
