"""NIS lab, written from the stub's docstrings: plain loops (one Cholesky per update for a
stack, forward substitution written out), chi2.isf for the band, validation inline."""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np
from scipy import stats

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


def _chol(C):
    n = C.shape[0]
    big = max(abs(C[i, i]) for i in range(n))
    for i in range(n):
        for j in range(i):
            if abs(C[i, j] - C[j, i]) > SYMMETRY_RTOL * big:
                raise np.linalg.LinAlgError("covariance not symmetric")
    return np.linalg.cholesky(C)


def _forward(L, B):
    """Solve L u = b for every row b of B (K, m): a loop over the m rows of L."""
    U = np.zeros_like(B)
    for i in range(B.shape[1]):
        U[:, i] = (B[:, i] - U[:, :i] @ L[i, :i]) / L[i, i]
    return U


def whiten(y, S):
    y = np.asarray(y, dtype=float)
    S = np.asarray(S, dtype=float)
    if not np.isfinite(y).all():
        raise ValueError("y not finite")
    if not np.isfinite(S).all():
        raise np.linalg.LinAlgError("S not finite")
    if y.ndim > 2:
        raise ValueError("y must be (m,) or (K, m)")
    Y = y.reshape(1, -1) if y.ndim < 2 else y
    K, m = Y.shape
    if S.ndim == 0 and m == 1:
        S = S.reshape(1, 1)
    if S.shape == (m, m):
        L = _chol(S)
        U = _forward(L, Y)
    elif S.shape == (K, m, m):
        U = np.array([_forward(_chol(S[k]), Y[k:k + 1])[0] for k in range(K)]).reshape(K, m)
    else:
        raise ValueError(f"S {S.shape} does not fit y {y.shape}")
    return U[0] if y.ndim < 2 else U


def nis(y, S):
    u = whiten(y, S)
    if np.ndim(y) < 2:
        return float(u @ u)
    return (u * u).sum(axis=1)


def nees(e, P):
    return nis(e, P)


def _n(value, name):
    if isinstance(value, (bool, float)):
        raise ValueError(f"{name} must be an integer")
    try:
        v = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer") from None
    if v < 1:
        raise ValueError(f"{name} must be >= 1")
    return v


def nis_band(N, m, alpha=0.05):
    N = _n(N, "N")
    m = _n(m, "m")
    alpha = float(alpha)
    if alpha <= 0 or alpha >= 1:
        raise ValueError("alpha must be in (0, 1)")
    dist = stats.chi2(N * m)
    return float(dist.isf(1 - alpha / 2)) / N, float(dist.isf(alpha / 2)) / N


def nis_band_wh(N, m, z=1.96):
    d = _n(N, "N") * _n(m, "m")
    N = d // m
    out = []
    for zq in (-z, z):
        out.append(d * (1 - 2 / (9 * d) + zq * math.sqrt(2 / (9 * d))) ** 3 / N)
    return out[0], out[1]


def rolling_nis(Y, S, N=50, alpha=0.05):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    N = _n(N, "N")
    K = Y.shape[0]
    if K < N:
        raise ValueError("fewer than N updates")
    values = nis(Y, S)
    csum = np.cumsum(np.concatenate([np.zeros(1), values]))
    means = (csum[N:] - csum[:K - N + 1]) / N
    lo, hi = nis_band(N, Y.shape[1], alpha)
    k = np.arange(N, K + 1, dtype=np.int64)
    return RollingNIS(k=k, mean=means, inside=np.logical_and(means >= lo, means <= hi))


def whiteness(y, z=1.96):
    y = np.asarray(y, dtype=float)
    if y.ndim != 1:
        raise ValueError("y must be 1-D")
    if len(y) < 2:
        raise ValueError("y needs 2 samples")
    if not np.isfinite(y).all():
        raise ValueError("y not finite")
    den = np.sum(y ** 2)
    if den == 0:
        raise ValueError("y is all zeros")
    rho1 = float(np.sum(y[1:] * y[:-1]) / den)
    threshold = z / math.sqrt(len(y))
    return Whiteness(rho1=rho1, threshold=threshold, is_white=abs(rho1) < threshold)


def whiteness_vec(Y, S, z=1.96):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2 or Y.shape[0] < 2:
        raise ValueError("Y must be (K, m) with K >= 2")
    U = whiten(Y, S)
    results = [whiteness(U[:, j], z) for j in range(U.shape[1])]
    rho = np.array([r.rho1 for r in results], dtype=float)
    thr = z / math.sqrt(Y.shape[0])
    return VectorWhiteness(rho1=rho, threshold=thr, is_white=np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    if not (0 < p < 1):
        raise ValueError("p must be in (0, 1)")
    d2 = np.atleast_1d(nis(Y, S)).astype(float)
    return d2, d2 < stats.chi2.ppf(p, Y.shape[1])
