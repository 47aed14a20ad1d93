"""TEMPORARY adapter: irls_lab API v2 names (/work/briefs/IRLS_API.md) while main has v1.

Chapter 3 is written against the v2 contract (kernel records, ``IRLSResult``,
``irls_batch``).  When the lab upgrade is on main, this module re-exports the
lab's own objects and nothing else; the v1 branch below is the adapter, to be
deleted together with this file (and the imports switched to ``irls_lab``)
once v2 has landed.  It adds no numerics of its own beyond the derivative of
each v1 kernel's influence, which v1 does not provide.
"""

from __future__ import annotations

import irls_lab

__all__ = ["Kernel", "get_kernel", "irls", "irls_batch", "weight_health"]

if hasattr(irls_lab, "irls_batch"):                       # v2 on main: the lab's own
    from irls_lab import irls, irls_batch, weight_health
    from irls_lab.kernels import Kernel, get_kernel
else:                                                      # v1: adapters
    from collections.abc import Callable
    from dataclasses import dataclass
    from types import SimpleNamespace

    import numpy as np

    from irls_lab import kernels as _k
    from irls_lab import mad_sigma

    @dataclass(frozen=True)
    class Kernel:
        name: str
        tune: str | None
        rho: Callable
        psi: Callable
        weight: Callable
        dpsi: Callable
        convex: bool
        bounded: bool
        redescending: bool
        about: str = ""

    def _out(v, r):
        return float(v) if np.ndim(r) == 0 else v

    def _huber_dpsi(r, delta):
        return _out(np.where(np.abs(np.asarray(r, float)) <= delta, 1.0, 0.0), r)

    def _cauchy_dpsi(r, c):
        t = (np.asarray(r, float) / c) ** 2
        return _out((1.0 - t) / (1.0 + t) ** 2, r)

    def _l2_dpsi(r, tune=None):
        return _out(np.ones_like(np.asarray(r, float)), r)

    _REC = {
        "l2": Kernel("l2", None, *_k.KERNELS["l2"], _l2_dpsi, True, False, False),
        "huber": Kernel("huber", "delta", *_k.KERNELS["huber"], _huber_dpsi, True, True, False),
        "cauchy": Kernel("cauchy", "c", *_k.KERNELS["cauchy"], _cauchy_dpsi, False, True, True),
    }

    def get_kernel(kernel):
        if isinstance(kernel, Kernel):
            return kernel
        if isinstance(kernel, str) and kernel.lower() in _REC:
            return _REC[kernel.lower()]
        raise ValueError(f"kernel must be one of {sorted(_REC)} or a Kernel; got {kernel!r}")

    @dataclass(frozen=True)
    class IRLSResult:
        theta: np.ndarray
        w: np.ndarray
        scale: float
        sweeps: int
        converged: bool
        theta_trace: np.ndarray
        sum_w_trace: np.ndarray

    @dataclass(frozen=True)
    class IRLSBatch:
        theta: np.ndarray
        w: np.ndarray
        scale: np.ndarray
        sweeps: np.ndarray
        converged: np.ndarray

    def irls(H, z, kernel, tune, theta0=None, scale="mad", iters=50, tol=1e-10):
        k = kernel.weight if isinstance(kernel, Kernel) else kernel
        theta, w, sweeps, trace = irls_lab.irls(H, z, k, tune, theta0=theta0, scale=scale,
                                                iters=iters, tol=tol)
        r = np.asarray(z, float) - np.asarray(H, float) @ theta
        s = mad_sigma(r) if isinstance(scale, str) else float(scale)
        return IRLSResult(theta, w, s, sweeps, trace["converged"], trace["theta"], trace["sum_w"])

    def irls_batch(H, Z, kernel, tune, theta0=None, scale="mad", iters=50, tol=1e-10):
        Z = np.atleast_2d(np.asarray(Z, float))
        starts = [None] * Z.shape[0]
        if theta0 is not None:
            t0 = np.asarray(theta0, float)
            starts = list(t0) if t0.ndim == 2 else [t0] * Z.shape[0]
        fits = [irls(H, zb, kernel, tune, theta0=s, scale=scale, iters=iters, tol=tol)
                for zb, s in zip(Z, starts, strict=True)]
        return IRLSBatch(np.array([f.theta for f in fits]), np.array([f.w for f in fits]),
                         np.array([f.scale for f in fits]), np.array([f.sweeps for f in fits]),
                         np.array([f.converged for f in fits]))

    def weight_health(w, expected_outlier_rate, down=0.5, tol=0.10):
        return SimpleNamespace(**irls_lab.weight_health(w, expected_outlier_rate, down, tol))
