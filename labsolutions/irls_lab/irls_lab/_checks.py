"""Input plumbing shared by every function of the lab (given, not graded).

One helper per idea, used by every public function: a finite float64 array
of a stated shape (:func:`as_finite`), a positive finite number
(:func:`as_tune`), a positive integer that is really an integer
(:func:`as_positive_int`: ``True`` and ``50.0`` are refused), and the shapes
of a design.  Each raises a ``ValueError`` that names what it expected.  They
hold no estimation logic, so the stub package keeps them as they are.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_finite(value: ArrayLike, name: str, shape: tuple[int | None, ...] | None = None
              ) -> NDArray[np.float64]:
    """``value`` as a finite float64 array; ``shape`` (None entries: any length) is enforced."""
    out = np.asarray(value, dtype=float)
    if shape is not None and (out.ndim != len(shape) or any(
            want is not None and got != want for got, want in zip(out.shape, shape, strict=True))):
        dims = ["N" if n is None else str(n) for n in shape]
        want = "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"
        raise ValueError(f"{name} must have shape {want}; got {out.shape}")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite; got non-finite entries")
    return out


def as_residuals(r: ArrayLike, name: str = "r") -> NDArray[np.float64]:
    """Return ``r`` as a finite float64 array (any shape)."""
    return as_finite(r, name)


def as_tune(value: object, name: str) -> float:
    """A kernel threshold or width (or a scale): a positive, finite Python float."""
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"{name} must be a positive number; got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number; got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be positive and finite; got {value!r}")
    return v


def as_positive_int(value: object, name: str) -> int:
    """A count: an integer >= 1.  ``True`` and ``50.0`` are refused (neither is an int)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be a positive integer; got {value!r}")
    return int(value)


def as_design(H: ArrayLike, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(H, z)`` as finite float64 with shapes (N, p) and (N,), N >= p."""
    H = as_finite(H, "H", (None, None))
    z = np.asarray(z, dtype=float)
    if z.ndim != 1 or z.shape[0] != H.shape[0]:
        raise ValueError(f"z must have shape ({H.shape[0]},) to match H {H.shape}; got {z.shape}")
    if H.shape[0] < H.shape[1]:
        raise ValueError(f"H {H.shape} has fewer rows than parameters")
    return H, as_finite(z, "z")


def as_theta(theta: ArrayLike, p: int, name: str = "theta") -> NDArray[np.float64]:
    """A parameter vector of shape (p,), float64 (a copy)."""
    t = np.asarray(theta, dtype=float)
    if t.shape != (p,):
        raise ValueError(f"{name} must have shape ({p},) to match H's {p} columns; got {t.shape}")
    return as_finite(t, name).copy()


def as_line_data(x: ArrayLike, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(x, z)`` as finite float64 vectors of one shape (N,), N >= 2."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim != 1 or z.shape != x.shape:
        raise ValueError(f"x and z must be vectors of one shape (N,); got {x.shape} and {z.shape}")
    if x.size < 2:
        raise ValueError(f"a line needs at least 2 points; got {x.size}")
    return as_finite(x, "x"), as_finite(z, "z")


def as_weights(w: ArrayLike, N: int) -> NDArray[np.float64]:
    """IRLS weights: shape (N,), finite and non-negative."""
    w = np.asarray(w, dtype=float)
    if w.shape != (N,):
        raise ValueError(f"w must have shape ({N},) to match the {N} rows; got {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and non-negative")
    return w


def as_unit_interval(value: ArrayLike, name: str, ndim: int) -> NDArray[np.float64]:
    """A finite float64 array of ``ndim`` dimensions whose entries lie in [0, 1]."""
    out = as_finite(value, name, (None,) * ndim)
    if np.any(out < 0) or np.any(out > 1):
        raise ValueError(f"{name} must lie in [0, 1]")
    return out


def scalar_or_array(out: NDArray[np.float64], like: ArrayLike) -> float | NDArray[np.float64]:
    """A Python float when the caller passed a scalar, else the array."""
    return float(out) if np.ndim(like) == 0 else out
