"""Input handling: innovations, covariances, counts."""

from __future__ import annotations

import numpy as np

RTOL = 1e-10


def innovations(y):
    """(Y as (K, m), whether y was a single innovation)."""
    arr = np.array(y, dtype=np.float64, ndmin=1)
    if arr.ndim == 1:
        out, single = arr[np.newaxis], True
    elif arr.ndim == 2:
        out, single = arr, False
    else:
        raise ValueError("innovations must be (m,) or (K, m)")
    if not np.isfinite(out).all():
        raise ValueError("innovations must be finite")
    return out, single


def covariance(S, K, m):
    """S checked against (K, m): returned as (m, m) or (K, m, m), symmetric."""
    C = np.asarray(S, dtype=np.float64)
    if C.ndim == 0 and m == 1:
        C = C.reshape(1, 1)
    if C.shape != (m, m) and C.shape != (K, m, m):
        raise ValueError(f"S {C.shape} does not fit innovations of shape ({K}, {m})")
    stack = C.reshape(-1, m, m)
    for one in stack:
        if not np.isfinite(one).all():
            raise np.linalg.LinAlgError("covariance with non-finite entries")
        if np.abs(one - one.T).max() > RTOL * np.abs(one.diagonal()).max():
            raise np.linalg.LinAlgError("covariance is not symmetric")
    return C


def count(value, name):
    if type(value) is bool or not np.issubdtype(type(value), np.integer) or value < 1:
        raise ValueError(f"{name} must be a positive integer")
    return int(value)
