"""WLS lab, written from the stub's docstrings: checks in one module, one stacked QR solver
in another (both wls and wls_sqrt use it), the Kalman gain by a positive-definite solve."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ._core import stacked_qr, whitened_rows
from ._inputs import covariance, design, finite, std_devs, vector

__all__ = ["wls", "wls_sqrt", "kalman_update"]


def wls(H, z, R=None, x0=None, P0=None):
    H, z = design(H, z)
    m, n = H.shape
    if R is not None:
        C = covariance(R, m, "R")
        H, z = whitened_rows(C, H), whitened_rows(C, z)
    if x0 is None and P0 is None:
        return stacked_qr(H, z)
    if x0 is None or P0 is None:
        raise ValueError("x0 needs P0 (and P0 needs x0)")
    x0 = vector(x0, n, "x0")
    C0 = covariance(P0, n, "P0")
    A = np.vstack([H, whitened_rows(C0, np.eye(n))])
    b = np.concatenate([z, whitened_rows(C0, x0)])
    return stacked_qr(A, b)


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H, z = design(H, z)
    m, n = H.shape
    s = std_devs(sigma, m, "sigma")
    A, b = H / s[:, None], z / s
    if x0 is not None or sigma0 is not None:
        if x0 is None or sigma0 is None:
            raise ValueError("x0 and sigma0 must be given together")
        x0 = vector(x0, n, "x0")
        s0 = std_devs(sigma0, n, "sigma0")
        A = np.concatenate([A, np.diag(1 / s0)])
        b = np.concatenate([b, x0 / s0])
    return stacked_qr(A, b)


def kalman_update(x, P, z, H, R):
    x, P, z, H = finite(x, "x"), finite(P, "P"), finite(z, "z"), finite(H, "H")
    if x.ndim != 1 or z.ndim != 1 or H.shape != (z.size, x.size) or P.shape != (x.size,) * 2:
        raise ValueError("shapes disagree")
    n, m = x.size, z.size
    if np.abs(P - P.T).max() > 1e-10 * np.abs(P.diagonal()).max():
        raise np.linalg.LinAlgError("P is not symmetric")
    Rc = covariance(R, m, "R")
    Rm = np.diag(Rc) if Rc.ndim == 1 else Rc
    np.linalg.cholesky(Rm)
    S = H @ P @ H.T + Rm
    S = 0.5 * (S + S.T)
    K = sla.solve(S, H @ P, assume_a="pos").T
    A = np.eye(n) - K @ H
    Pn = A @ P @ A.T + K @ Rm @ K.T
    return x + K @ (z - H @ x), 0.5 * (Pn + Pn.T)
