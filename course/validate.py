"""Input validation for the course's own models: one helper per idea.

The simulations take their inputs from a chapter, a test, a command line or
a browser, so they check them at the door and say what was wrong.  Each idea
is checked here, once, the same way everywhere:

``positive_int(n, "N")``             an integer count: rejects ``True`` and ``50.0``
``positive_float(q, "q")``           a finite real number > 0 (not a bool)
``in_range(rho, "rho", 0, 1)``       a finite real in ``[lo, hi)`` (or ``[lo, hi]``)
``one_of(form, "form", choices)``    one of a fixed set of names
``symmetric(P, "P")``                a square matrix symmetric to ``SYMMETRY_RTOL``

The lab references (``nis_lab``, ``wls_lab``, ``irls_lab``) have their own
checks in their own packages: a student's package cannot import ``course``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["SYMMETRY_RTOL", "positive_int", "positive_float", "in_range", "one_of", "symmetric"]

#: A covariance is symmetric when ``max|A - A^T| <= SYMMETRY_RTOL * max|A|``: a few
#: hundred ulps of float64, far above the rounding of a symmetric product and far
#: below any asymmetry a bug produces.
SYMMETRY_RTOL = 1e-10


def positive_int(value, name: str, *, minimum: int = 1) -> int:
    """``value`` as an ``int`` >= ``minimum``; a bool or a float is refused.

    ``50.0`` is refused although it is whole: a count that arrives as a float
    was computed somewhere, and the caller should say so with ``int(...)``.

    >>> positive_int(50, "N"), positive_int(np.int64(3), "N"), positive_int(0, "seed", minimum=0)
    (50, 3, 0)
    >>> positive_int(True, "N")
    Traceback (most recent call last):
    ...
    ValueError: N must be an integer >= 1; got True
    >>> positive_int(50.0, "N")
    Traceback (most recent call last):
    ...
    ValueError: N must be an integer >= 1; got 50.0
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral) \
            or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def _real(value, name: str) -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number; got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return x


def positive_float(value, name: str) -> float:
    """``value`` as a finite ``float`` > 0 (ints allowed, bools refused).

    >>> positive_float(1, "r"), positive_float(0.1, "q")
    (1.0, 0.1)
    >>> positive_float(0.0, "q")
    Traceback (most recent call last):
    ...
    ValueError: q must be positive; got 0.0
    """
    x = _real(value, name)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive; got {value!r}")
    return x


def in_range(value, name: str, lo: float, hi: float, *, include_hi: bool = False) -> float:
    """``value`` as a finite ``float`` in ``[lo, hi)``, or ``[lo, hi]`` with ``include_hi``.

    >>> in_range(0.9, "rho", 0.0, 1.0)
    0.9
    >>> in_range(1.0, "rho", 0.0, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: rho must lie in [0, 1); got 1.0
    """
    x = _real(value, name)
    if not (lo <= x < hi or (include_hi and x == hi)):
        raise ValueError(f"{name} must lie in [{lo:g}, {hi:g}{']' if include_hi else ')'}; "
                         f"got {value!r}")
    return x


def one_of(value, name: str, choices) -> str:
    """``value`` if it is one of ``choices``.

    >>> one_of("joseph", "form", ("naive", "joseph"))
    'joseph'
    """
    if value not in tuple(choices):
        raise ValueError(f"{name} must be one of {tuple(choices)}; got {value!r}")
    return value


def symmetric(A, name: str) -> np.ndarray:
    """``A`` as a float64 square array, checked symmetric to :data:`SYMMETRY_RTOL`.

    >>> symmetric([[2.0, 1.0], [1.0, 3.0]], "P").shape
    (2, 2)
    >>> symmetric([[2.0, 1.0], [1.1, 3.0]], "P")
    Traceback (most recent call last):
    ...
    ValueError: P is not symmetric (max |P - P^T| = 0.1, scale 3), so it is not a covariance
    """
    M = np.asarray(A, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"{name} must be a square matrix; got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} has non-finite entries")
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    gap = float(np.max(np.abs(M - M.T))) if M.size else 0.0
    if gap > SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} is not symmetric (max |{name} - {name}^T| = {gap:.3g}, "
                         f"scale {scale:.3g}), so it is not a covariance")
    return M
