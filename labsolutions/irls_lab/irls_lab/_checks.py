"""Input plumbing shared by every function of the lab (given, not graded).

These helpers turn array-likes into float64 arrays of the documented shapes
and raise a ``ValueError`` that names the shapes when they disagree.  They
hold no estimation logic, so the stub package keeps them as they are.
"""

from __future__ import annotations

import math

import numpy as np


def as_residuals(r, name="r"):
    """Return ``r`` as a finite float64 array (any shape)."""
    out = np.asarray(r, dtype=float)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite; got non-finite entries")
    return out


def as_tune(value, name):
    """A kernel threshold or width: a positive, finite Python float."""
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"{name} must be a positive number; got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number; got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be positive and finite; got {value!r}")
    return v


def as_design(H, z):
    """Return ``(H, z)`` as float64 with shapes (N, p) and (N,), N >= p."""
    H = np.asarray(H, dtype=float)
    z = np.asarray(z, dtype=float)
    if H.ndim != 2:
        raise ValueError(f"H must have shape (N, p); got {H.shape}")
    if z.ndim != 1 or z.shape[0] != H.shape[0]:
        raise ValueError(f"z must have shape ({H.shape[0]},) to match H {H.shape}; got {z.shape}")
    if H.shape[0] < H.shape[1]:
        raise ValueError(f"H {H.shape} has fewer rows than parameters")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(z))):
        raise ValueError("H and z must be finite")
    return H, z


def as_theta(theta, p, name="theta"):
    """A parameter vector of shape (p,), float64."""
    t = np.asarray(theta, dtype=float)
    if t.shape != (p,):
        raise ValueError(f"{name} must have shape ({p},) to match H's {p} columns; got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} must be finite")
    return t.copy()


def as_line_data(x, z):
    """Return ``(x, z)`` as float64 vectors of one shape (N,), N >= 2."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim != 1 or z.shape != x.shape:
        raise ValueError(f"x and z must be vectors of one shape (N,); got {x.shape} and {z.shape}")
    if x.size < 2:
        raise ValueError(f"a line needs at least 2 points; got {x.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ValueError("x and z must be finite")
    return x, z


def as_weights(w, N):
    """IRLS weights: shape (N,), finite and non-negative."""
    w = np.asarray(w, dtype=float)
    if w.shape != (N,):
        raise ValueError(f"w must have shape ({N},) to match the {N} rows; got {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and non-negative")
    return w


def scalar_or_array(out, like):
    """A Python float when the caller passed a scalar, else the array."""
    return float(out) if np.ndim(like) == 0 else out
