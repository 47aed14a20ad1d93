"""The linear algebra: solves against S and its factor."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def solve_pos(C, B):
    """S^-1 b for each row b of B, by scipy's symmetric positive-definite solver."""
    if C.ndim == 2:
        return sla.solve(C, B.T, assume_a="pos").T
    return np.stack([sla.solve(C[k], B[k], assume_a="pos") for k in range(B.shape[0])])


def lower_solve(C, B):
    """u with L u = b for each row, L the lower Cholesky factor of C, vectorised over rows."""
    L = np.linalg.cholesky(C)
    U = np.empty_like(B)
    for i in range(B.shape[1]):
        acc = B[:, i].copy()
        for j in range(i):
            acc -= L[..., i, j] * U[:, j]
        U[:, i] = acc / L[..., i, i]
    return U
