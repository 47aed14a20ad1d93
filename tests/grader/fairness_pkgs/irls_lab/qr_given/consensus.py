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
    N = x.size
    for v in (i, j):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not 0 <= v < N:
            raise ValueError(f"index {v!r} out of range for {N} points")
    if x[i] == x[j]:
        raise ValueError("x[i] == x[j]: a vertical line has no slope")
    b = (z[j] - z[i]) / (x[j] - x[i])
    return np.array([z[i] - b * x[i], b])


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
    N = x.size
    h = N // 2 + 1
    I, J = np.triu_indices(N, k=1)
    ok = x[I] != x[J]
    if not ok.any():
        raise ValueError("every x value is the same")
    I, J = I[ok], J[ok]
    b = (z[J] - z[I]) / (x[J] - x[I])
    a = z[I] - b * x[I]
    best, best_score = 0, np.inf
    step = max(1, _BLOCK // N)
    for start in range(0, I.size, step):
        sl = slice(start, start + step)
        r2 = (z[None, :] - a[sl, None] - b[sl, None] * x[None, :]) ** 2
        score = np.partition(r2, h - 1, axis=1)[:, h - 1]
        k = int(np.argmin(score))
        if score[k] < best_score:
            best, best_score = start + k, score[k]
    return np.array([a[best], b[best]])
