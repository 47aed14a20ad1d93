"""WLS lab, written from the stub's docstrings: every estimate as one stacked, whitened
least-squares problem solved by ``numpy.linalg.lstsq`` (its rank decides singularity), the
covariance from the triangular factor of a QR; the Kalman gain by two triangular solves."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["wls", "wls_sqrt", "kalman_update"]

SYMMETRY_RTOL = 1e-10


def _arr(a, name, ndim=None):
    a = np.asarray(a, dtype=float)
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s)")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} is not finite")
    return a


def _root(C, k, name):
    """A lower factor F with C = F F^T, as a (k,) vector for a diagonal C."""
    C = _arr(C, name)
    if C.ndim == 0:
        C = C * np.ones(k)
    if C.ndim == 1:
        if C.shape[0] != k:
            raise ValueError(f"{name}: expected {k} variances")
        if not np.all(C > 0):
            raise np.linalg.LinAlgError(f"{name} is not positive definite")
        return np.sqrt(C)
    if C.shape != (k, k):
        raise ValueError(f"{name}: expected ({k}, {k})")
    scale = np.max(np.abs(np.diagonal(C)))
    if np.max(np.abs(C - C.T)) > SYMMETRY_RTOL * scale:
        raise np.linalg.LinAlgError(f"{name} is not symmetric")
    return sla.cholesky(C, lower=True)


def _divide(F, A):
    if F.ndim == 1:
        return (A.T / F).T
    return sla.solve_triangular(F, A, lower=True)


def _solve_stacked(A, b):
    n = A.shape[1]
    x, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    if rank < n:
        raise np.linalg.LinAlgError("the whitened system is rank deficient")
    r = np.linalg.qr(A, mode="r")
    Rinv = sla.solve_triangular(r, np.eye(n))
    return x, Rinv @ Rinv.T


def _design(H, z):
    H = _arr(H, "H")
    z = _arr(z, "z", 1)
    H = H.reshape(-1, 1) if H.ndim == 1 else H
    if H.ndim != 2 or H.shape[0] != z.shape[0]:
        raise ValueError("H and z do not fit")
    return H, z


def wls(H, z, R=None, x0=None, P0=None):
    H, z = _design(H, z)
    m, n = H.shape
    rows, rhs = [H], [z]
    if R is not None:
        F = _root(R, m, "R")
        rows, rhs = [_divide(F, H)], [_divide(F, z)]
    if x0 is not None or P0 is not None:
        if x0 is None or P0 is None:
            raise ValueError("a prior needs both x0 and P0")
        x0 = _arr(x0, "x0", 1)
        if x0.shape != (n,):
            raise ValueError("x0 does not fit H")
        G = _root(P0, n, "P0")
        rows.append(_divide(G, np.eye(n)))
        rhs.append(_divide(G, x0))
    return _solve_stacked(np.vstack(rows), np.concatenate(rhs))


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H, z = _design(H, z)
    m, n = H.shape
    if (x0 is None) ^ (sigma0 is None):
        raise ValueError("x0 and sigma0 come together")
    s = _arr(sigma, "sigma")
    s = np.broadcast_to(s, (m,)) if s.ndim == 0 else s
    if s.shape != (m,) or np.any(s <= 0):
        raise ValueError("sigma must be positive, a scalar or (m,)")
    A, b = H / s[:, None], z / s
    if x0 is not None:
        x0 = _arr(x0, "x0", 1)
        s0 = _arr(sigma0, "sigma0")
        s0 = np.broadcast_to(s0, (n,)) if s0.ndim == 0 else s0
        if x0.shape != (n,) or s0.shape != (n,) or np.any(s0 <= 0):
            raise ValueError("x0 and sigma0 must be (n,), sigma0 positive")
        A = np.vstack([A, np.eye(n) / s0[:, None]])
        b = np.concatenate([b, x0 / s0])
    return _solve_stacked(A, b)


def kalman_update(x, P, z, H, R):
    x = _arr(x, "x", 1)
    P = _arr(P, "P", 2)
    z = _arr(z, "z", 1)
    H = _arr(H, "H", 2)
    n, m = x.shape[0], z.shape[0]
    if P.shape != (n, n) or H.shape != (m, n):
        raise ValueError("shapes of x, P, z, H disagree")
    if np.max(np.abs(P - P.T)) > SYMMETRY_RTOL * np.max(np.abs(np.diag(P))):
        raise np.linalg.LinAlgError("P is not symmetric")
    F = _root(R, m, "R")
    Rm = np.diag(F * F) if F.ndim == 1 else F @ F.T
    S = H @ P @ H.T + Rm
    L = sla.cholesky(S, lower=True)
    # K^T = S^-1 H P: forward then backward substitution with the factor of S
    Kt = sla.solve_triangular(L.T, sla.solve_triangular(L, H @ P, lower=True), lower=False)
    K = Kt.T
    A = np.eye(n) - K @ H
    return x + K @ (z - H @ x), A @ P @ A.T + K @ Rm @ K.T
