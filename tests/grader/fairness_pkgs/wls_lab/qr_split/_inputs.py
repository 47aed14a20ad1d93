"""Argument checks for the WLS lab."""

from __future__ import annotations

import numpy as np

RTOL = 1e-10


def finite(value, name):
    out = np.asarray(value, dtype=np.float64)
    if not np.isfinite(out).all():
        raise ValueError(f"{name}: non-finite entries")
    return out


def design(H, z):
    H = finite(H, "H")
    z = finite(z, "z")
    if H.ndim == 1:
        H = H[:, np.newaxis]
    if H.ndim != 2:
        raise ValueError("H must be (m, n)")
    if z.ndim != 1 or len(z) != len(H):
        raise ValueError("z must be (m,) with H's m")
    return H, z


def vector(value, n, name):
    v = finite(value, name)
    if v.shape != (n,):
        raise ValueError(f"{name} must be ({n},)")
    return v


def covariance(value, k, name):
    """A (k, k) symmetric covariance or a (k,) vector of positive variances."""
    C = finite(value, name)
    if C.ndim == 0:
        C = np.repeat(C, k)
    if C.ndim == 1:
        if len(C) != k:
            raise ValueError(f"{name} must have {k} variances")
        if (C <= 0).any():
            raise np.linalg.LinAlgError(f"{name}: variance not positive")
        return C
    if C.shape != (k, k):
        raise ValueError(f"{name} must be ({k}, {k})")
    tol = RTOL * np.abs(C.diagonal()).max()
    if (np.abs(C - C.T) > tol).any():
        raise np.linalg.LinAlgError(f"{name} is not symmetric")
    return C


def std_devs(value, k, name):
    s = finite(value, name)
    if s.ndim == 0:
        s = np.repeat(s, k)
    if s.shape != (k,) or (s <= 0).any():
        raise ValueError(f"{name}: {k} positive standard deviations expected")
    return s
