"""WLS lab, written from the stub's docstrings: the normal equations by
``scipy.linalg.solve(assume_a="pos")`` (its ill-conditioning warning turned into the
LinAlgError the docstring asks for), the square-root form by a column-pivoted QR, and a
Kalman update with no symmetrising step."""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

__all__ = ["wls", "wls_sqrt", "kalman_update"]


def _f(v, name):
    v = np.asarray(v, dtype=float)
    if not np.isfinite(v).all():
        raise ValueError(f"{name} is not finite")
    return v


def _check_sym(C, name):
    if abs(C - C.T).max() > 1e-10 * abs(np.diag(C)).max():
        raise np.linalg.LinAlgError(f"{name} not symmetric")


def _info_parts(C, A, b, name):
    """(A^T C^-1 A, A^T C^-1 b) for a covariance C given as scalar, variances or matrix."""
    k = A.shape[0]
    C = _f(C, name)
    if C.ndim == 0:
        C = np.full(k, C.item())
    if C.ndim == 1:
        if C.size != k:
            raise ValueError(f"{name} has the wrong length")
        if (C <= 0).any():
            raise np.linalg.LinAlgError(f"{name} variances must be positive")
        Aw, bw = A / np.sqrt(C)[:, None], b / np.sqrt(C)
    else:
        if C.shape != (k, k):
            raise ValueError(f"{name} has the wrong shape")
        _check_sym(C, name)
        L = np.linalg.cholesky(C)
        Aw = sla.solve_triangular(L, A, lower=True)
        bw = sla.solve_triangular(L, b, lower=True)
    return Aw.T @ Aw, Aw.T @ bw


def wls(H, z, R=None, x0=None, P0=None):
    H = _f(H, "H")
    z = _f(z, "z")
    if H.ndim == 1:
        H = H[:, None]
    if H.ndim != 2 or z.ndim != 1 or z.size != H.shape[0]:
        raise ValueError("H must be (m, n) and z (m,)")
    n = H.shape[1]
    if R is None:
        lam, eta = H.T @ H, H.T @ z
    else:
        lam, eta = _info_parts(R, H, z, "R")
    if (x0 is None) != (P0 is None):
        raise ValueError("give x0 and P0 together")
    if x0 is not None:
        x0 = _f(x0, "x0")
        if x0.shape != (n,):
            raise ValueError("x0 must be (n,)")
        lam0, eta0 = _info_parts(P0, np.eye(n), x0, "P0")
        lam, eta = lam + lam0, eta + eta0
    with warnings.catch_warnings():
        warnings.simplefilter("error", sla.LinAlgWarning)
        try:
            x = sla.solve(lam, eta, assume_a="pos")
        except sla.LinAlgWarning:
            raise np.linalg.LinAlgError("singular information matrix") from None
    L = np.linalg.cholesky(lam)
    Li = sla.solve_triangular(L, np.eye(n), lower=True)
    return x, Li.T @ Li


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H = _f(H, "H")
    z = _f(z, "z")
    if H.ndim == 1:
        H = H[:, None]
    if H.ndim != 2 or z.ndim != 1 or z.size != H.shape[0]:
        raise ValueError("H must be (m, n) and z (m,)")
    m, n = H.shape
    sig = _f(sigma, "sigma") * np.ones(m)
    if sig.shape != (m,) or (sig <= 0).any():
        raise ValueError("sigma must be positive, scalar or (m,)")
    A, b = H / sig[:, None], z / sig
    if x0 is not None or sigma0 is not None:
        if x0 is None or sigma0 is None:
            raise ValueError("x0 and sigma0 together")
        x0 = _f(x0, "x0")
        s0 = _f(sigma0, "sigma0") * np.ones(n)
        if x0.shape != (n,) or s0.shape != (n,) or (s0 <= 0).any():
            raise ValueError("x0, sigma0 must be (n,), sigma0 positive")
        A = np.vstack([A, np.eye(n) / s0[:, None]])
        b = np.hstack([b, x0 / s0])
    if A.shape[0] < n:
        raise np.linalg.LinAlgError("underdetermined")
    Q, Rq, piv = sla.qr(A, mode="economic", pivoting=True)
    d = np.abs(np.diag(Rq))
    if d[-1] <= d[0] * max(A.shape) * np.finfo(float).eps:
        raise np.linalg.LinAlgError("rank deficient")
    x = np.empty(n)
    x[piv] = sla.solve_triangular(Rq, Q.T @ b)
    Ri = sla.solve_triangular(Rq, np.eye(n))       # A P = Q R: (A^T A)^-1 = P R^-1 R^-T P^T
    Pc = np.empty((n, n))
    Pc[np.ix_(piv, piv)] = Ri @ Ri.T
    return x, Pc


def kalman_update(x, P, z, H, R):
    x, P, z, H, R = (_f(v, nm) for v, nm in zip((x, P, z, H, R), "xPzHR", strict=True))
    if x.ndim != 1 or P.shape != (x.size, x.size):
        raise ValueError("x must be (n,) and P (n, n)")
    if z.ndim != 1 or H.shape != (z.size, x.size):
        raise ValueError("z must be (m,) and H (m, n)")
    _check_sym(P, "P")
    m = z.size
    if R.ndim < 2:
        R = R * np.ones(m)
        if R.shape != (m,):
            raise ValueError("R has the wrong length")
        if (R <= 0).any():
            raise np.linalg.LinAlgError("R must be positive definite")
        R = np.diag(R)
    elif R.shape != (m, m):
        raise ValueError("R has the wrong shape")
    else:
        _check_sym(R, "R")
        np.linalg.cholesky(R)
    PHt = P @ H.T
    S = H @ PHt + R
    K = sla.solve(S, PHt.T, assume_a="pos").T
    IKH = np.eye(x.size) - K @ H
    return x + K @ (z - H @ x), IKH @ P @ IKH.T + K @ R @ K.T
