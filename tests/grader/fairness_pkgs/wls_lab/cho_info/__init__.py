"""WLS lab, written from the stub's docstrings: the information form with SciPy's
cho_factor / cho_solve (a pivot test for rank), QR for the square-root form, and a
Kalman gain by cho_solve."""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve, qr, solve_triangular

__all__ = ["wls", "wls_sqrt", "kalman_update"]

RTOL = 1e-10
EPS = np.finfo(float).eps


def _finite(a, name):
    a = np.asarray(a, dtype=float)
    if not np.isfinite(a).all():
        raise ValueError(f"{name} has non-finite entries")
    return a


def _design(H, z):
    H, z = _finite(H, "H"), _finite(z, "z")
    if H.ndim == 1:
        H = H[:, None]
    if H.ndim != 2 or z.shape != (H.shape[0],):
        raise ValueError(f"H {H.shape} and z {z.shape} do not fit")
    return H, z


def _symmetric(C, name):
    if np.abs(C - C.T).max() > RTOL * np.abs(np.diag(C)).max():
        raise np.linalg.LinAlgError(f"{name} is not symmetric")


def _information(C, k, name):
    """C^-1 as a dense (k, k) matrix for a diagonal C, or None and the factor for a full C."""
    C = _finite(C, name)
    if C.ndim == 0:
        C = np.full(k, float(C))
    if C.ndim == 1:
        if C.shape != (k,):
            raise ValueError(f"{name} must have {k} variances")
        if np.any(C <= 0):
            raise np.linalg.LinAlgError(f"{name} has a non-positive variance")
        return ("diag", np.sqrt(C))
    if C.shape != (k, k):
        raise ValueError(f"{name} must be ({k}, {k})")
    _symmetric(C, name)
    return ("full", np.linalg.cholesky(C))


def _apply(F, A):
    """F^-1 A for a factor from _information."""
    kind, f = F
    if kind == "diag":
        return A / (f[:, None] if A.ndim == 2 else f)
    return solve_triangular(f, A, lower=True)


def wls(H, z, R=None, x0=None, P0=None):
    H, z = _design(H, z)
    m, n = H.shape
    if (x0 is None) != (P0 is None):
        raise ValueError("x0 and P0 go together")
    if R is None:
        A, b = H, z
    else:
        F = _information(R, m, "R")
        A, b = _apply(F, H), _apply(F, z)
    lam = A.T @ A
    eta = A.T @ b
    if x0 is not None:
        x0 = _finite(x0, "x0")
        if x0.shape != (n,):
            raise ValueError("x0 must be (n,)")
        G = _information(P0, n, "P0")
        Ai = _apply(G, np.eye(n))
        lam = lam + Ai.T @ Ai
        eta = eta + Ai.T @ _apply(G, x0)
    try:
        c, low = cho_factor(lam, lower=True)
    except np.linalg.LinAlgError:
        raise np.linalg.LinAlgError("information matrix is singular") from None
    if np.min(np.diag(c)) ** 2 <= n * EPS * np.max(np.diag(lam)):
        raise np.linalg.LinAlgError("information matrix is singular to working precision")
    x = cho_solve((c, low), eta)
    P = cho_solve((c, low), np.eye(n))
    return x, 0.5 * (P + P.T)


def _sds(s, k, name):
    s = _finite(s, name)
    if s.ndim == 0:
        s = np.full(k, float(s))
    if s.shape != (k,):
        raise ValueError(f"{name} must be a scalar or ({k},)")
    if np.any(s <= 0):
        raise ValueError(f"{name} must be positive")
    return s


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H, z = _design(H, z)
    m, n = H.shape
    if (x0 is None) != (sigma0 is None):
        raise ValueError("x0 and sigma0 go together")
    s = _sds(sigma, m, "sigma")
    A, b = H / s[:, None], z / s
    if x0 is not None:
        x0 = _finite(x0, "x0")
        if x0.shape != (n,):
            raise ValueError("x0 must be (n,)")
        s0 = _sds(sigma0, n, "sigma0")
        A = np.vstack([A, np.diag(1.0 / s0)])
        b = np.concatenate([b, x0 / s0])
    if A.shape[0] < n:
        raise np.linalg.LinAlgError("fewer rows than unknowns")
    Q, Rq = qr(A, mode="economic")
    d = np.abs(np.diag(Rq))
    if d.min() <= max(A.shape) * EPS * d.max():
        raise np.linalg.LinAlgError("rank deficient")
    x = solve_triangular(Rq, Q.T @ b)
    Ri = solve_triangular(Rq, np.eye(n))
    return x, Ri @ Ri.T


def kalman_update(x, P, z, H, R):
    x, P, z, H = (_finite(a, nm) for a, nm in ((x, "x"), (P, "P"), (z, "z"), (H, "H")))
    n = x.shape[0] if x.ndim == 1 else -1
    if x.ndim != 1 or P.shape != (n, n) or H.ndim != 2 or H.shape[1] != n:
        raise ValueError("x, P and H do not fit")
    m = H.shape[0]
    if z.shape != (m,):
        raise ValueError("z does not fit H")
    _symmetric(P, "P")
    R = _finite(R, "R")
    if R.ndim == 0:
        R = np.full(m, float(R))
    if R.ndim == 1:
        if R.shape != (m,):
            raise ValueError("R does not fit z")
        if np.any(R <= 0):
            raise np.linalg.LinAlgError("R is not positive definite")
        R = np.diag(R)
    if R.shape != (m, m):
        raise ValueError("R does not fit z")
    _symmetric(R, "R")
    np.linalg.cholesky(R)                       # LinAlgError unless R is positive definite
    S = H @ P @ H.T + R
    F = cho_factor(0.5 * (S + S.T), lower=True)
    K = cho_solve(F, H @ P).T                   # P H^T S^-1, P and S symmetric
    IKH = np.eye(n) - K @ H
    P_post = IKH @ P @ IKH.T + K @ R @ K.T
    return x + K @ (z - H @ x), 0.5 * (P_post + P_post.T)
