"""NIS lab, written from the stub's docstrings: the quadratic form through a symmetric
eigendecomposition (eigh, used as a factorisation: y^T S^-1 y = sum (q_i^T y)^2 / lambda_i),
whitening by a batched LU solve against the Cholesky factor, y checked after S."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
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


def _check_cov(S):
    """A float covariance of shape (), (m, m) or (K, m, m), symmetric (else LinAlgError)."""
    S = np.asarray(S, dtype=float)
    if S.ndim == 0:
        S = S.reshape(1, 1)
    if S.ndim not in (2, 3) or S.shape[-1] != S.shape[-2]:
        raise ValueError(f"S must be a scalar, (m, m) or (K, m, m); got {S.shape}")
    if not np.isfinite(S).all():
        raise np.linalg.LinAlgError("S has non-finite entries")
    diag = np.abs(np.diagonal(S, axis1=-2, axis2=-1)).max(axis=-1)
    asym = np.abs(S - np.swapaxes(S, -1, -2)).max(axis=(-2, -1))
    if np.any(asym > SYMMETRY_RTOL * diag):
        raise np.linalg.LinAlgError("S is not symmetric")
    return S


def _pair(y, S):
    """(Y (K, m), S (m, m) or (K, m, m), single) with the shapes checked against each other."""
    scalar_S = np.ndim(S) == 0
    S = _check_cov(S)
    Y = np.asarray(y, dtype=float)
    single = Y.ndim < 2
    if Y.ndim == 0:
        Y = Y.reshape(1, 1)
    elif Y.ndim == 1:
        Y = Y[None, :]
    elif Y.ndim != 2:
        raise ValueError(f"y must be (m,) or (K, m); got {Y.shape}")
    if not np.isfinite(Y).all():
        raise ValueError("y must be finite")
    K, m = Y.shape
    if scalar_S and m != 1:
        raise ValueError("a scalar S is for m = 1 only")
    if S.shape[-1] != m or (S.ndim == 3 and S.shape[0] != K):
        raise ValueError(f"S {S.shape} does not match y {Y.shape}")
    return Y, S, single


def whiten(y, S):
    Y, S, single = _pair(y, S)
    L = np.linalg.cholesky(S)                         # LinAlgError if not positive definite
    if L.ndim == 2:
        U = np.linalg.solve(L, Y.T).T
    else:
        U = np.linalg.solve(L, Y[:, :, None])[:, :, 0]
    return U[0] if single else U


def nis(y, S):
    Y, S, single = _pair(y, S)
    lam, Q = np.linalg.eigh(S)
    if np.any(lam <= 0.0):
        raise np.linalg.LinAlgError("S is not positive definite")
    if S.ndim == 2:
        proj = Y @ Q                                 # (K, m): q_i^T y for each row
    else:
        proj = np.einsum("kij,ki->kj", Q, Y)
    d = np.sum(proj * proj / lam, axis=-1)
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def _positive_int(v, name):
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v <= 0:
        raise ValueError(f"{name} must be a positive integer")
    return int(v)


def nis_band(N, m, alpha=0.05):
    if not (np.isfinite(alpha) and 0 < alpha < 1):
        raise ValueError("alpha must be in (0, 1)")
    N = _positive_int(N, "N")
    dof = N * _positive_int(m, "m")
    return float(chi2.isf(1 - alpha / 2, dof) / N), float(chi2.isf(alpha / 2, dof) / N)


def nis_band_wh(N, m, z=1.96):
    N = _positive_int(N, "N")
    d = N * _positive_int(m, "m")
    a = 2.0 / (9.0 * d)

    def quantile(zq):
        return d * (1.0 - a + zq * math.sqrt(a)) ** 3

    return quantile(-z) / N, quantile(z) / N


def rolling_nis(Y, S, N=50, alpha=0.05):
    N = _positive_int(N, "N")
    Yv = np.asarray(Y, dtype=float)
    if Yv.ndim != 2:
        raise ValueError("Y must be two-dimensional, (K, m)")
    if Yv.shape[0] < N:
        raise ValueError("K < N: no complete window")
    values = np.asarray(nis(Yv, S))
    prefix = np.zeros(values.size + 1)
    prefix[1:] = np.cumsum(values)
    mean = (prefix[N:] - prefix[:-N]) / N
    lo, hi = nis_band(N, Yv.shape[1], alpha)
    inside = (lo <= mean) & (mean <= hi)
    return RollingNIS(np.arange(N, Yv.shape[0] + 1).astype(np.int64), mean, inside)


def _lag1(U):
    """Lag-1 autocorrelation of each column of U (K, m)."""
    den = np.einsum("ij,ij->j", U, U)
    if np.any(den == 0):
        raise ValueError("a channel is all zeros")
    return np.einsum("ij,ij->j", U[1:], U[:-1]) / den


def whiteness(y, z=1.96):
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.shape[0] < 2 or not np.isfinite(y).all():
        raise ValueError("y must be a finite 1-D array of at least 2 samples")
    rho = float(_lag1(y[:, None])[0])
    thr = float(z / np.sqrt(y.shape[0]))
    return Whiteness(rho, thr, bool(abs(rho) < thr))


def whiteness_vec(Y, S, z=1.96):
    Yv = np.asarray(Y, dtype=float)
    if Yv.ndim != 2 or Yv.shape[0] < 2:
        raise ValueError("Y must be (K, m) with K >= 2")
    rho = _lag1(whiten(Yv, S))
    thr = float(z / np.sqrt(Yv.shape[0]))
    return VectorWhiteness(rho, thr, np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    if not 0 < p < 1:
        raise ValueError("p must be in (0, 1)")
    Yv = np.asarray(Y, dtype=float)
    if Yv.ndim != 2:
        raise ValueError("Y must be (K, m)")
    u = whiten(Yv, S)
    d2 = np.einsum("ij,ij->i", u, u)
    return d2, d2 < chi2.ppf(p, Yv.shape[1])
