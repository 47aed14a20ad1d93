"""Benchmarks of the lab references: rolling_nis, irls_batch, and the drills page they feed.

Each row is timed next to its anchor in the same run (``course.timing.best_time``,
the fastest of several runs):

* ``rolling_nis`` on one hour at 50 Hz (180,000 two-dimensional updates, one
  covariance per update, N = 500) against the per-update ``numpy.linalg.solve``
  loop (the anchor also says how far apart the two answers are);
* ``irls_batch`` on the drills' 20,000 clean bench draws (Huber, delta = 0.2,
  raw residuals, to convergence) against ``irls`` called once per draw (timed
  on a subset and scaled; the anchor says so);
* the drills page (``book/drills.md``) executed as the build executes it: a
  fresh kernel, every cell, wall clock.

Prints through ``bench/run.py``; asserts nothing.  Alone:
``.venv/bin/python bench/run.py --only labs``.
"""

from __future__ import annotations

import time

import numpy as np
from common import Row, fmt_seconds  # bench/run.py puts bench/ on the path

from course.paths import BOOK
from course.timing import best_time

HOUR_AT_50HZ = 180_000
WINDOW = 500
DRAWS = 20_000


def _stack(rng: np.random.Generator, K: int) -> np.ndarray:
    A = rng.standard_normal((K, 2, 2))
    return A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(2)


def rolling_nis_row(quick: bool) -> Row:
    from nis_lab import rolling_nis

    rng = np.random.default_rng(42)
    S = _stack(rng, HOUR_AT_50HZ)
    Y = np.einsum("kij,kj->ki", np.linalg.cholesky(S), rng.standard_normal((HOUR_AT_50HZ, 2)))
    fast = best_time(lambda: rolling_nis(Y, S, N=WINDOW), repeats=5 if quick else 15)

    def loop():
        values = np.array([y @ np.linalg.solve(s, y) for y, s in zip(Y, S, strict=True)])
        c = np.concatenate(([0.0], np.cumsum(values)))
        return (c[WINDOW:] - c[:-WINDOW]) / WINDOW

    slow = best_time(loop, repeats=1)
    gap = np.max(np.abs(rolling_nis(Y, S, N=WINDOW).mean / loop() - 1.0))
    return Row(figure=f"rolling_nis, {HOUR_AT_50HZ:,} 2-D updates (one S each), N = {WINDOW}",
               now=fmt_seconds(fast), goal="<= 10 ms",
               anchor=f"per-update solve loop: {fmt_seconds(slow)} ({slow / fast:.0f}x); "
                      f"answers agree to {gap:.1e} relative",
               met=fast <= 0.010)


def irls_batch_row(quick: bool) -> Row:
    from drills import bench
    from irls_lab import irls, irls_batch

    Z = bench.clean_draws(DRAWS, 2024)
    args = dict(kernel="huber", tune=0.2, scale=1.0, iters=10_000, tol=1e-12)
    fast = best_time(lambda: irls_batch(bench.H, Z, **args), repeats=2 if quick else 3)
    n = 400 if quick else 2_000
    per_fit = best_time(lambda: [irls(bench.H, z, **args) for z in Z[:n]], repeats=1) / n
    slow = per_fit * DRAWS
    return Row(figure=f"irls_batch, {DRAWS:,} clean bench fits (Huber, delta 0.2)",
               now=fmt_seconds(fast), goal=">= 50x the per-fit loop",
               anchor=f"irls per fit: {fmt_seconds(slow)} for {DRAWS:,} (timed on {n:,}, "
                      f"scaled): {slow / fast:.0f}x",
               met=slow / fast >= 50)


def drills_page_row(quick: bool) -> Row:
    import jupytext
    from nbclient import NotebookClient

    def execute():
        nb = jupytext.read(BOOK / "drills.md")
        NotebookClient(nb, kernel_name="python3", timeout=600,
                       resources={"metadata": {"path": str(BOOK)}}).execute()

    t0 = time.perf_counter()
    execute()
    first = time.perf_counter() - t0
    page = first if quick else min(first, best_time(execute, repeats=2))
    empty = jupytext.reads("```{code-cell} ipython3\nimport drills.bank\n```\n", fmt="md:myst")
    start = best_time(lambda: NotebookClient(empty, kernel_name="python3").execute(), repeats=2)
    return Row(figure="drills page (book/drills.md) executed, 2 x 20,000 fits included",
               now=fmt_seconds(page), goal="<= 5 s",
               anchor=f"a kernel that only imports the bank: {fmt_seconds(start)}",
               met=page <= 5.0)


def rows(quick: bool = False) -> list[Row]:
    """The labs' rows of ``make bench`` (see the module docstring)."""
    return [rolling_nis_row(quick), irls_batch_row(quick), drills_page_row(quick)]
