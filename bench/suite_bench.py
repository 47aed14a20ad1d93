"""Benchmark of ``make test`` on a fresh clone: the venv, the book, the suite on every core.

A clone of the repository's ``HEAD`` (committed files only, no ``.venv``, no
``_build``) in a scratch folder runs, one after the other:

* ``make venv`` -- the bootstrap (uv installs the lock; its download cache is
  whatever this machine already holds, which the row says);
* ``make book`` -- every chapter executed, one Sphinx pass;
* ``make test`` -- the suite on every core (pytest-xdist), the book already
  built (its no-change rebuild is in this figure);
* anchor: ``TEST_JOBS=0 make test`` in the same clone -- the same suite in one
  process, as ``make test`` ran it before.

The goal (issue 9) is the first three together.  A second row is the suite's
CPU floor: the busy core-seconds of the whole machine during ``make test``
(``/proc/stat``, so anything else running counts too) divided by the number
of cores -- the wall time no scheduling of the same work can go under.

The full run takes about twenty minutes here; ``--quick`` runs the same steps
with the suite cut to ``tests/labs`` (to see that the machinery works, not to
measure the goal).
Prints through ``bench/run.py`` (``make bench``); asserts nothing.  Alone:
``.venv/bin/python bench/run.py --only suite``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from common import Row, fmt_seconds  # bench/run.py puts bench/ on the path

from course.paths import ROOT

GOAL = 300.0          # seconds: make test on a fresh clone, the venv included (issue 9)
QUICK_TESTS = "tests/labs"


def _make(clone: Path, target: str, *assign: str) -> float:
    """Time ``make TARGET VAR=value...`` in the clone (make variables, not the environment:
    the suite's own subprocesses, pytest runs among them, must not inherit them)."""
    t0 = time.perf_counter()
    proc = subprocess.run(["make", target, *assign], cwd=clone, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"make {target} failed in {clone}:\n"
                           + proc.stdout[-3000:] + proc.stderr[-3000:])
    return elapsed


def _busy_seconds() -> float:
    """Busy CPU seconds of the whole machine since boot, all cores (``/proc/stat``)."""
    fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    user, nice, system, _idle, _iowait, irq, softirq, steal = (int(x) for x in fields[:8])
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def _uv_cache_state() -> str:
    cache = Path(os.environ.get("UV_CACHE_DIR") or Path.home() / ".cache" / "uv")
    return "uv cache present" if cache.is_dir() and any(cache.iterdir()) else "uv cache empty"


def rows(quick: bool = False) -> list[Row]:
    scratch = Path(tempfile.mkdtemp(prefix="suite-bench-"))
    clone = scratch / "clone"
    try:
        subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)],
                       check=True)
        cache = _uv_cache_state()
        cut = (f"TESTS={QUICK_TESTS}",) if quick else ()
        venv = _make(clone, "venv")
        book = _make(clone, "book")
        busy = _busy_seconds()
        suite = _make(clone, "test", *cut)
        busy = _busy_seconds() - busy
        serial = _make(clone, "test", *cut, "TEST_JOBS=0")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    total = venv + book + suite
    cores = os.cpu_count() or 1
    what = f"tests: {QUICK_TESTS} only (--quick)" if quick else "the whole suite"
    return [
        Row(figure=f"make test, fresh clone: venv + book + suite ({what}; {cache})",
            now=f"{fmt_seconds(total)} (venv {venv:.0f} s, book {book:.0f} s, "
                f"suite {suite:.0f} s)",
            goal=f"<= {GOAL:.0f} s", met=None if quick else total <= GOAL,
            anchor=f"suite in one process (TEST_JOBS=0): {fmt_seconds(serial)} "
                   f"({serial / suite:.1f}x the suite on every core)"),
        Row(figure=f"make test's suite: its CPU floor, busy core-seconds / {cores} cores "
                   f"({what})",
            now=fmt_seconds(busy / cores),
            goal=f"<= {GOAL - venv - book:.0f} s (the goal less this run's venv and book)",
            met=None if quick else busy / cores <= GOAL - venv - book,
            anchor=f"the suite's wall time: {fmt_seconds(suite)}, the cores "
                   f"{100 * busy / (cores * suite):.0f} % busy"),
    ]
