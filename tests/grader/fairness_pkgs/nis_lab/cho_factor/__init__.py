"""NIS lab, written from the stub's docstrings: SciPy's cho_factor / cho_solve for the
quadratic form, solve_triangular for whitening, S checked before y."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.stats import chi2

__all__ = ["nis", "nees", "whiten", "nis_band", "nis_band_wh", "rolling_nis", "RollingNIS",
           "whiteness", "Whiteness", "whiteness_vec", "VectorWhiteness", "gate_batch"]

SYMMETRY_RTOL = 1e-10


@dataclass(frozen=True)
class RollingNIS:
    k: np.ndarray
    mean: np.ndarray
    inside: np.ndarray


@dataclass(frozen=True)
class Whiteness:
    rho1: float
    threshold: float
    is_white: bool


@dataclass(frozen=True)
class VectorWhiteness:
    rho1: np.ndarray
    threshold: float
    is_white: np.ndarray


def _covariances(S, K, m):
    """S as a (K, m, m) stack (a shared S is repeated as a view)."""
    S = np.asarray(S, dtype=float)
    if S.ndim == 0:
        if m != 1:
            raise ValueError("a scalar S needs m = 1")
        S = S.reshape(1, 1)
    if S.ndim == 2:
        if S.shape != (m, m):
            raise ValueError(f"S must be ({m}, {m}); got {S.shape}")
        return np.broadcast_to(S, (K, m, m))
    if S.ndim != 3 or S.shape != (K, m, m):
        raise ValueError(f"S must be ({m}, {m}) or ({K}, {m}, {m}); got {S.shape}")
    return S


def _factor(C):
    """Lower Cholesky factor of one covariance, after its symmetry check."""
    if not np.all(np.isfinite(C)):
        raise np.linalg.LinAlgError("S is not finite")
    if np.max(np.abs(C - C.T)) > SYMMETRY_RTOL * np.max(np.abs(np.diag(C))):
        raise np.linalg.LinAlgError("S is not symmetric")
    try:
        return cho_factor(C, lower=True)
    except np.linalg.LinAlgError as exc:
        raise np.linalg.LinAlgError(f"S is not positive definite: {exc}") from None


def _rows(y):
    Y = np.asarray(y, dtype=float)
    if Y.ndim > 2:
        raise ValueError(f"y must be (m,) or (K, m); got {Y.shape}")
    if not np.all(np.isfinite(Y)):
        raise ValueError("y must be finite")
    return np.atleast_2d(Y) if Y.ndim < 2 else Y, Y.ndim < 2


def _shared(S, K, m):
    """True when S is one matrix for every row (so it is factored once)."""
    return np.ndim(S) < 3


def whiten(y, S):
    Y, single = _rows(y)
    K, m = Y.shape
    C = _covariances(S, K, m)
    if _shared(S, K, m):
        c, _ = _factor(np.array(C[0]))
        U = solve_triangular(np.tril(c), Y.T, lower=True).T
    else:
        U = np.empty_like(Y)
        for k in range(K):
            c, _ = _factor(np.array(C[k]))
            U[k] = solve_triangular(np.tril(c), Y[k], lower=True)
    return U[0] if single else U


def nis(y, S):
    Y, single = _rows(y)
    K, m = Y.shape
    C = _covariances(S, K, m)
    if _shared(S, K, m):
        F = _factor(np.array(C[0]))
        d = np.sum(Y * cho_solve(F, Y.T).T, axis=1)
    else:
        d = np.array([Y[k] @ cho_solve(_factor(np.array(C[k])), Y[k]) for k in range(K)])
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def _count(v, name):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise ValueError(f"{name} must be a positive integer; got {v!r}")
    return int(v)


def nis_band(N, m, alpha=0.05):
    N, m = _count(N, "N"), _count(m, "m")
    if not 0.0 < alpha < 1.0:
        raise ValueError("alpha must lie in (0, 1)")
    lo, hi = chi2.ppf([alpha / 2, 1 - alpha / 2], N * m) / N
    return float(lo), float(hi)


def nis_band_wh(N, m, z=1.96):
    N, m = _count(N, "N"), _count(m, "m")
    d = N * m
    v = 2.0 / (9.0 * d)
    edge = [d * (1.0 - v + s * math.sqrt(v)) ** 3 / N for s in (-z, z)]
    return edge[0], edge[1]


def rolling_nis(Y, S, N=50, alpha=0.05):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    N = _count(N, "N")
    K, m = Y.shape
    if K < N:
        raise ValueError(f"need at least N = {N} updates; got {K}")
    v = nis(Y, S)
    c = np.concatenate(([0.0], np.cumsum(v)))
    mean = (c[N:] - c[:-N]) / N
    lo, hi = nis_band(N, m, alpha)
    return RollingNIS(np.arange(N, K + 1, dtype=np.int64), mean, (mean >= lo) & (mean <= hi))


def whiteness(y, z=1.96):
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise ValueError("y must be a 1-D channel of at least 2 samples")
    if not np.all(np.isfinite(y)):
        raise ValueError("y must be finite")
    energy = float(y @ y)
    if energy == 0.0:
        raise ValueError("y is all zeros")
    rho = float(y[1:] @ y[:-1]) / energy
    thr = z / math.sqrt(y.size)
    return Whiteness(rho, thr, abs(rho) < thr)


def whiteness_vec(Y, S, z=1.96):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2 or Y.shape[0] < 2:
        raise ValueError("Y must be (K, m) with K >= 2")
    U = whiten(Y, S)
    rho = np.array([whiteness(U[:, j], z).rho1 for j in range(U.shape[1])])
    thr = z / math.sqrt(Y.shape[0])
    return VectorWhiteness(rho, thr, np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    if not 0.0 < p < 1.0:
        raise ValueError("p must lie in (0, 1)")
    d2 = np.asarray(nis(Y, S), dtype=float)
    return d2, d2 < chi2.ppf(p, Y.shape[1])
