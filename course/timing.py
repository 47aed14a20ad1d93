"""The one timing helper: the fastest of several runs.

Used wherever the course times something -- chapter cells that report a
measured cost, the complexity checks of the hidden suites, the benchmark
scripts.  The minimum over repeats is the least disturbed run (the machine is
shared; noise only ever adds time), which is what a ratio between two methods
timed in the same run should compare.  Timings are measurements, never
assertions: a test may compare two timings taken in the same process, not a
timing against a constant.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from course.validate import positive_int

__all__ = ["best_time"]


def best_time(call: Callable[[], object], repeats: int = 5, number: int = 1,
              clock: Callable[[], float] = time.perf_counter) -> float:
    """Seconds per call of ``call()``: the fastest of ``repeats`` rounds of ``number`` calls.

    Parameters
    ----------
    call : callable
        Zero-argument function to time.
    repeats : int
        Rounds; the fastest round is kept.
    number : int
        Calls per round (raise it for calls much shorter than a millisecond).
    clock : callable, optional
        Seconds now; the wall clock by default (the grader passes the CPU clock
        of a sandboxed worker, :meth:`grader.student.Student.clock`).

    Returns
    -------
    float
        Seconds of ``clock`` per call in the fastest round.

    Examples
    --------
    >>> best_time(lambda: sum(range(1000)), repeats=3, number=10) > 0
    True
    """
    repeats = positive_int(repeats, "repeats")
    number = positive_int(number, "number")
    best = float("inf")
    for _ in range(repeats):
        t0 = clock()
        for _ in range(number):
            call()
        best = min(best, (clock() - t0) / number)
    return best
