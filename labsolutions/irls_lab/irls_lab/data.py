"""The lesson's small data sets, frozen (given to the student).

Each function returns fresh float64 arrays, so a caller that edits them in
place cannot change what the next caller sees.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["bench_points", "four_points", "BENCH_OUTLIER", "BENCH_PULL"]

# The fitting bench of Chapter 4 with its "one outlier" preset: fourteen
# (x, z) pairs near z = 1 + 2x, rounded to four decimals.  Point 6 has been
# pulled down by 13.0 from its clean position.
_BENCH = (
    (0.0000, 1.9658), (0.7692, 2.5146), (1.5385, 3.7458), (2.3077, 5.6427),
    (3.0769, 7.1057), (3.8462, 9.0134), (4.6154, -3.0243), (5.3846, 11.3434),
    (6.1538, 12.7725), (6.9231, 15.3868), (7.6923, 16.8053), (8.4615, 18.3178),
    (9.2308, 19.2894), (10.0000, 21.0286),
)
BENCH_OUTLIER = 6
BENCH_PULL = 13.0

# Chapter 3's brutal little problem: three points on z = 1 + 2x and one bad
# association at x = 3 (it should have read 7).
_FOUR = ((0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 0.0))


def bench_points(clean: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The fitting bench's fourteen points.

    Frozen to four decimals, so every chapter, drill and test sees the same
    data; a fresh copy on every call.

    Parameters
    ----------
    clean : bool, optional
        False (default): the "one outlier" preset, point ``BENCH_OUTLIER``
        pulled down by ``BENCH_PULL``.  True: the same points with that pull
        undone, i.e. the bench after Reset.

    Returns
    -------
    x : ndarray, shape (14,), float64
        Abscissae (model units).
    z : ndarray, shape (14,), float64
        Measurements (measurement units; the noise is about 0.35 sigma-units).

    Examples
    --------
    >>> x, z = bench_points()
    >>> x.shape, float(z[BENCH_OUTLIER])
    ((14,), -3.0243)
    >>> round(float(bench_points(clean=True)[1][BENCH_OUTLIER]), 4)
    9.9757
    """
    pts = np.array(_BENCH, dtype=float)
    x, z = pts[:, 0].copy(), pts[:, 1].copy()
    if clean:
        z[BENCH_OUTLIER] += BENCH_PULL
    return x, z


def four_points() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Chapter 3's four-point line problem: ``x = (0, 1, 2, 3)``, ``z = (1, 3, 5, 0)``.

    The outlier is the last point: it should have read 7.

    Returns
    -------
    x : ndarray, shape (4,), float64
        Abscissae (model units).
    z : ndarray, shape (4,), float64
        Measurements, the last one the bad association.

    Examples
    --------
    >>> four_points()[1]
    array([1., 3., 5., 0.])
    """
    pts = np.array(_FOUR, dtype=float)
    return pts[:, 0].copy(), pts[:, 1].copy()
