"""The floor under a cold ``grade``: the imports its two processes cannot skip.

A cold ``python -m grader grade`` is two fresh interpreters working at once:
the grading process (the grader, pytest, the reference package and the hidden
suite's modules) and the sandboxed worker (NumPy, the lab's pre-imports that
the submission's code names -- here the reference's -- then the package).
Before the first test can run both must have imported what they import; on
this 2-core machine they run side by side.  This script starts exactly those
two import lists as two plain interpreters at the same moment and times until
both end -- no sandbox, no tests, no pipes -- which is a floor no grading
design that keeps pytest and the process split can go under.  It prints the
floor beside a cold ``grade`` of the reference measured in the same run, and
what the suite's tests add on top (the remainder).

The floor leaves out imports a test triggers later (``basin_fold``'s
reference imports ``scipy.optimize`` inside the call), so for irls_lab the
remainder includes them.
"""

from __future__ import annotations

import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from common import Row, fmt_seconds
from grader_bench import COLD_GOAL, PY, ROOT, bench_cold, make_submissions

from course.labs import LABS, Lab
from grader.pipeline import named_preimports


def _imports(lab: Lab) -> tuple[str, str]:
    """(grading process, worker): the two processes' start-up imports as one-liners.
    The worker pre-imports what the reference's code names (as for any submission)."""
    sources = {str(p): p.read_text() for p in lab.package_dir.rglob("*.py")}
    pre = "".join(f"import {m}\n" for m in named_preimports(lab.preimport, sources))
    grading = (f"import grader.pipeline, pytest, {lab.name}\n"
               f"import importlib, pkgutil, {lab.suite} as s\n"
               f"for m in pkgutil.iter_modules(s.__path__):\n"
               f"    importlib.import_module('{lab.suite}.' + m.name)\n")
    worker = f"import numpy\n{pre}"
    return grading, worker


def side_by_side(lab: Lab) -> float:
    """Wall seconds until both import lists, started together, have finished."""
    t = time.perf_counter()
    procs = [subprocess.Popen([PY, "-c", code], cwd=ROOT) for code in _imports(lab)]
    for p in procs:
        if p.wait() != 0:
            raise SystemExit(f"the import floor of {lab.name} failed to import")
    return time.perf_counter() - t


def rows(quick: bool = False) -> list[Row]:
    """Per lab: the floor and a cold grade, interleaved (k rounds), so load hits both alike."""
    k = 3 if quick else 7
    out: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="floor-bench-") as where:
        for lab in LABS:
            side_by_side(lab)                                  # bytecode caches written
            subs = make_submissions(lab, 1, Path(where) / lab.name)
            floors, colds = [], []
            for _ in range(k):
                floors.append(side_by_side(lab))
                colds += bench_cold(lab, subs, 1)
            floor, cold = statistics.median(floors), statistics.median(colds)
            left = (f"leaves {fmt_seconds(COLD_GOAL - floor)} for the tests"
                    if floor < COLD_GOAL else "is under the floor")
            extra = (f"floor + {fmt_seconds(cold - floor)}" if cold >= floor
                     else "below the floor: a noisy run")
            out.append(Row(f"cold `grade` floor, {lab.name}: its two processes' imports "
                           f"side by side (median of {k})", fmt_seconds(floor),
                           f"<= {COLD_GOAL:g} s {left}",
                           f"cold `grade`, interleaved: {fmt_seconds(cold)} = {extra}", None))
    return out


if __name__ == "__main__":
    from run import table
    print(table([("floor", r) for r in rows()]))
