"""Benchmarks of the book build: a clean build, a no-change rebuild, each chapter's execution.

* **Clean build** -- ``_build/`` removed, the venv present, ``python -m
  course.book.build`` as ``make book`` runs it (every notebook executed, on one
  worker per core, then one Sphinx pass).  Anchor: the same run's notebooks
  executed one after another (the sum of their execution times), which is
  what a serial build spends before Sphinx starts.
* **No-change rebuild** -- the same command again: every page from the cache.
* **Each chapter** -- its execution time in the clean build (kernel start to
  last cell), from ``_build/execution.json``.  Anchor: its share of the
  serial sum.

The clean build *replaces* ``_build/`` (with an equivalent one).  ``--quick``
skips it and reports the no-change rebuild and the last recorded execution
times.  Prints through ``bench/run.py`` (``make bench``); asserts nothing.
Alone: ``.venv/bin/python bench/run.py --only book``.

One chapter, several times, without a build (``_build/`` untouched)::

    .venv/bin/python bench/book_bench.py --chapter ch4_fitting_bench --repeats 3

executes the page as the build does (a fresh kernel each time, cwd ``book/``)
and prints every run's execution time and their median against the chapter's
goal.  Compare two trees by running it in each, one after the other.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time

from common import Row, fmt_seconds  # bench/run.py puts bench/ on the path

from course.book.build import TIMES
from course.paths import BUILD, ROOT

CLEAN_GOAL = 45.0      # seconds, issue 9
REBUILD_GOAL = 8.0
CHAPTER_GOALS = {"ch4_fitting_bench": 10.0}   # seconds of execution, issue 14


def _build() -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "course.book.build"], cwd=ROOT,
                          capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError("the book build failed:\n" + proc.stdout[-2000:] + proc.stderr[-2000:])
    return elapsed


def _times() -> dict[str, float]:
    return json.loads(TIMES.read_text()) if TIMES.exists() else {}


def rows(quick: bool = False) -> list[Row]:
    out = []
    clean = None
    if not quick:
        shutil.rmtree(BUILD, ignore_errors=True)
        clean = _build()
        serial = sum(_times().values())
        out.append(Row(figure="clean make book (venv present, _build removed)",
                       now=fmt_seconds(clean), goal=f"<= {CLEAN_GOAL:.0f} s",
                       anchor=f"the notebooks one after another: {fmt_seconds(serial)} "
                              "of execution alone",
                       met=clean <= CLEAN_GOAL))
    rebuild = _build()
    out.append(Row(figure="no-change rebuild (every page from the cache)",
                   now=fmt_seconds(rebuild), goal=f"<= {REBUILD_GOAL:.0f} s",
                   anchor=(f"clean build in the same run: {fmt_seconds(clean)}" if clean
                           else "clean build not run (--quick)"),
                   met=rebuild <= REBUILD_GOAL))
    times = _times()
    serial = sum(times.values()) or 1.0
    for page, seconds in sorted(times.items(), key=lambda kv: -kv[1]):
        out.append(Row(figure=f"execute {page}", now=fmt_seconds(seconds), goal="-",
                       anchor=f"{100 * seconds / serial:.0f} % of the serial execution "
                              f"({fmt_seconds(serial)})" + ("" if clean else ", last build"),
                       met=None))
    return out


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children: the kernels."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def chapter_runs(page: str, repeats: int = 3) -> list[tuple[float, float]]:
    """Execute ``book/<page>.md`` ``repeats`` times as the build executes it (the build's own
    worker, a fresh kernel each time).  Returns (execution seconds, kernel CPU seconds) per
    run: on a shared machine the CPU time moves much less with the load than the wall time."""
    from course.book.build import KERNEL_ENV, _execute

    os.environ.update(KERNEL_ENV)            # one BLAS thread, Agg, fixed hash seed: the build's
    path = ROOT / "book" / f"{page}.md"
    runs = []
    for _ in range(repeats):
        cpu0 = _children_cpu()
        _, _, seconds, error = _execute(str(path), 600)
        if error:
            raise RuntimeError(f"{page} failed to execute:\n{error[-2000:]}")
        runs.append((seconds, _children_cpu() - cpu0))
    return runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Execute one chapter several times; print the median.")
    ap.add_argument("--chapter", required=True, help="a page of book/, e.g. ch4_fitting_bench")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    runs = chapter_runs(args.chapter, args.repeats)
    goal = CHAPTER_GOALS.get(args.chapter)
    med = statistics.median(t for t, _ in runs)
    print(f"{ROOT}: execute {args.chapter}, {args.repeats} runs: "
          + ", ".join(f"{t:.2f} s (kernel CPU {c:.2f} s)" for t, c in runs)
          + f"; median {med:.2f} s, CPU {statistics.median(c for _, c in runs):.2f} s"
          + (f" (goal <= {goal:.0f} s)" if goal else "")
          + f"; load average {load0:.2f} -> {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
