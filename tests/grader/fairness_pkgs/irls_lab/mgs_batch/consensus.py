"""A deterministic consensus start for a line: least median of squares over all pairs.

A robust kernel refines; it cannot find the right basin once an outlier has
dragged the start.  Consensus does the finding: every pair of points defines
a candidate line, and the candidate whose *median* squared residual is
smallest wins, because a median does not care how far the worst half of the
points lie (Rousseeuw, 1984).  Trying every pair instead of sampling makes
the answer deterministic: the same data always give the same start.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import as_finite, as_line_data

__all__ = ["line_design", "two_point_line", "lmeds_line"]

# Rows of the pair-by-point residual table evaluated at once; bounds memory
# at about 8 MB for any N.
_BLOCK = 1 << 20


def line_design(x: ArrayLike) -> NDArray[np.float64]:
    """Design matrix of the line ``z = a + b x``: rows ``(1, x_i)`` (given).

    Every line fit of the lab uses it, so the parameters are always
    ``theta = (a, b)``, intercept first.

    Parameters
    ----------
    x : array_like, shape (N,), float64
        Abscissae, in model units.

    Returns
    -------
    ndarray, shape (N, 2), float64
        Column 0 multiplies the intercept ``a``, column 1 the slope ``b``.

    Raises
    ------
    ValueError
        If ``x`` is not one-dimensional and finite.

    Examples
    --------
    >>> line_design([0.0, 1.0, 2.0])
    array([[1., 0.],
           [1., 1.],
           [1., 2.]])
    """
    x = as_finite(x, "x", (None,))
    return np.column_stack([np.ones_like(x), x])


def two_point_line(x: ArrayLike, z: ArrayLike, i: int, j: int) -> NDArray[np.float64]:
    """The exact line through points ``i`` and ``j``: ``theta = (a, b)``.

    The minimal sample of a line fit -- what RANSAC draws, and, aimed at an
    outlier and its neighbour, the worst legal start for a redescending
    kernel.

    Parameters
    ----------
    x, z : array_like, shape (N,), float64
        Abscissae (model units) and measurements.
    i, j : int
        Indices of the two points, ``0 <= i, j < N``.

    Returns
    -------
    ndarray, shape (2,), float64
        Intercept and slope.

    Raises
    ------
    ValueError
        If an index is out of range or ``x[i] == x[j]`` (a vertical line has
        no slope).

    Examples
    --------
    >>> two_point_line([0.0, 1.0, 2.0, 3.0], [1.0, 3.0, 5.0, 0.0], 0, 1)
    array([1., 2.])
    """
    x, z = as_line_data(x, z)
    N = len(x)
    if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 0 <= v < N
               for v in (i, j)):
        raise ValueError("i and j must be indices 0 <= i, j < N")
    if x[i] == x[j]:
        raise ValueError("x[i] == x[j]")
    b = (z[i] - z[j]) / (x[i] - x[j])
    return np.array([z[i] - b * x[i], b], dtype=float)


def lmeds_line(x: ArrayLike, z: ArrayLike) -> NDArray[np.float64]:
    """Fit the least-median-of-squares line over all pairs of points (deterministic).

    For every pair ``i < j`` with ``x[i] != x[j]`` the exact line through the
    two points is scored by the ``h``-th smallest squared residual over all N
    points, ``h = N // 2 + 1`` (the median that tolerates just under half the
    points being wrong).  The lowest score wins; ties go to the first pair in
    ``(i, j)`` order.  Cost: O(N^3) arithmetic for the N(N-1)/2 candidates.

    Parameters
    ----------
    x, z : array_like, shape (N,), float64
        Abscissae (model units) and measurements; N >= 2 and at least two
        distinct x values.

    Returns
    -------
    ndarray, shape (2,), float64
        Intercept and slope of the winning line.

    Raises
    ------
    ValueError
        If the shapes disagree or every x value is the same.

    Examples
    --------
    Three good points and one bad association: the consensus ignores it.

    >>> lmeds_line([0.0, 1.0, 2.0, 3.0], [1.0, 3.0, 5.0, 0.0])
    array([1., 2.])
    """
    x, z = as_line_data(x, z)
    N = len(x)
    h = N // 2 + 1
    i, j = np.triu_indices(N, 1)                       # in (i, j) order
    keep = x[i] != x[j]
    if not np.any(keep):
        raise ValueError("every x value is the same")
    i, j = i[keep], j[keep]
    b = (z[j] - z[i]) / (x[j] - x[i])
    a = z[i] - b * x[i]
    scores = np.empty(i.size)
    rows = max(1, _BLOCK // N)
    for s in range(0, i.size, rows):
        e = slice(s, s + rows)
        r2 = np.square(z - a[e, None] - b[e, None] * x)
        scores[e] = np.sort(r2, axis=1)[:, h - 1]
    k = int(np.argmin(scores))                          # first of equal scores
    return np.array([a[k], b[k]])
