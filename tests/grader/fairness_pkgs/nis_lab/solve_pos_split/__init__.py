"""NIS lab, written from the stub's docstrings: helpers in two modules, the quadratic form by
``scipy.linalg.solve(assume_a="pos")``, the band by the regularised gamma function."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import gammaincinv
from scipy.stats import chi2

from ._shapes import count, covariance, innovations
from ._solve import lower_solve, solve_pos

__all__ = ["nis", "nees", "whiten", "nis_band", "nis_band_wh", "rolling_nis", "RollingNIS",
           "whiteness", "Whiteness", "whiteness_vec", "VectorWhiteness", "gate_batch"]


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


def whiten(y, S):
    Y, single = innovations(y)
    U = lower_solve(covariance(S, *Y.shape), Y)
    return U[0] if single else U


def nis(y, S):
    Y, single = innovations(y)
    C = covariance(S, *Y.shape)
    d = np.einsum("ij,ij->i", Y, solve_pos(C, Y))
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def nis_band(N, m, alpha=0.05):
    N, m = count(N, "N"), count(m, "m")
    if not 0 < alpha < 1:
        raise ValueError("alpha outside (0, 1)")
    half = N * m / 2.0
    # chi2 quantile q of d dof = 2 * P^-1(d / 2, q)
    return (float(2.0 * gammaincinv(half, alpha / 2) / N),
            float(2.0 * gammaincinv(half, 1 - alpha / 2) / N))


def nis_band_wh(N, m, z=1.96):
    N, m = count(N, "N"), count(m, "m")
    d = N * m
    s2 = 2 / (9 * d)
    cube = [(1 - s2 + sign * z * s2 ** 0.5) ** 3 for sign in (-1, 1)]
    return d * cube[0] / N, d * cube[1] / N


def rolling_nis(Y, S, N=50, alpha=0.05):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    K, m = Y.shape
    N = count(N, "N")
    if N > K:
        raise ValueError("window longer than the sequence")
    c = np.add.accumulate(np.concatenate(([0.0], nis(Y, S))))
    mean = (c[N:] - c[:K - N + 1]) / N
    lo, hi = nis_band(N, m, alpha)
    return RollingNIS(np.arange(N, K + 1, dtype=np.int64), mean, (mean >= lo) & (mean <= hi))


def whiteness(y, z=1.96):
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise ValueError("need a 1-D channel with N >= 2")
    if not np.isfinite(y).all() or not y.any():
        raise ValueError("channel must be finite and not all zeros")
    rho = float(np.correlate(y[1:], y[:-1])[0] / np.correlate(y, y)[0])
    thr = z / np.sqrt(y.size)
    return Whiteness(rho, float(thr), bool(abs(rho) < thr))


def whiteness_vec(Y, S, z=1.96):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2 or len(Y) < 2:
        raise ValueError("Y must be (K, m), K >= 2")
    U = whiten(Y, S)
    rho = (U[1:] * U[:-1]).sum(0) / (U * U).sum(0)
    thr = float(z / np.sqrt(len(Y)))
    return VectorWhiteness(rho, thr, np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    Y = np.asarray(Y, dtype=float)
    if not 0 < p < 1:
        raise ValueError("p outside (0, 1)")
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    d2 = nis(Y, S)
    return d2, d2 < chi2.ppf(p, Y.shape[1])
