"""One solver for both forms: the whitened rows and the prior rows stacked, Householder QR."""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular


def whitened_rows(C, A):
    """L^-1 A for C = L L^T (C a (k, k) matrix, or (k,) variances)."""
    if C.ndim == 1:
        s = np.sqrt(C)
        return A / s.reshape((-1,) + (1,) * (A.ndim - 1))
    L = np.linalg.cholesky(C)
    return solve_triangular(L, A, lower=True)


def stacked_qr(A, b):
    """argmin |A x - b| and (A^T A)^-1 from the R factor, refusing a numerically singular A."""
    n = A.shape[1]
    if A.shape[0] < n:
        raise np.linalg.LinAlgError("fewer rows than unknowns")
    Q, R = np.linalg.qr(A)
    d = np.abs(R.diagonal())
    if d.min() <= 10 * max(A.shape) * np.finfo(float).eps * d.max():
        raise np.linalg.LinAlgError("rank deficient system")
    x = solve_triangular(R, Q.T @ b)
    W = solve_triangular(R, np.eye(n), trans="T")        # R^-T
    return x, W.T @ W
