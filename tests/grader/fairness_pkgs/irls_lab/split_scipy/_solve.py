"""The one least-squares solver of this submission: SciPy's economic QR."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def qr_least_squares(A, b, error):
    """argmin |A x - b| by QR; raises ``error`` when A's rank is below its width."""
    n = A.shape[1]
    if A.shape[0] < n:
        raise error
    Q, R = sla.qr(A, mode="economic")
    d = np.abs(np.diag(R))
    if d.min() <= max(A.shape) * np.finfo(float).eps * d.max():
        raise error
    return sla.solve_triangular(R, Q.T @ b)
