"""SciPy's robust least squares as a test oracle, driven to convergence.

``scipy.optimize.least_squares`` stops on its own tolerances (``xtol``,
``ftol``, ``gtol``, all 1e-15 here), and on a flat robust cost those stop it
where the parameters are still ~1e-8 from the stationary point: the bench's
Cauchy fit differed from a converged IRLS by 1.77e-8 on one machine and by
less on another (the stopping point depends on the BLAS and the CPU).  A
comparison at ``abs=1e-8`` then tests the oracle's stopping rule, not the code
under test.

So the oracle is polished: from SciPy's point, exact Newton steps on SciPy's
own robust cost (its ``rho`` for ``loss`` and ``f_scale``, written out here,
independent of the lab's IRLS), each accepted only where the Hessian is
positive definite and the cost does not rise.  Near a strict minimum Newton
converges quadratically, so a few steps bring the oracle to rounding level
(``Oracle.step`` is the size of the last Newton step taken, an estimate of
the distance left).  Solves go through Cholesky (the no-inverse rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import least_squares

#: The same tolerances every caller used before: SciPy's own stopping rule.
SCIPY_TOL = {"xtol": 1e-15, "ftol": 1e-15, "gtol": 1e-15}


@dataclass(frozen=True)
class Oracle:
    """A robust fit: ``x`` the parameters (n,), ``cost`` SciPy's cost 0.5 Σ ρ(f²) at
    ``x``, ``success`` SciPy's flag, ``newton_steps`` the polishing steps taken and
    ``step`` the norm of the last one (0 when none was needed)."""

    x: np.ndarray
    cost: float
    success: bool
    newton_steps: int
    step: float


def _rho(s: np.ndarray, loss: str, C: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SciPy's ρ(s) for ``loss`` with ``f_scale`` C, and its first two derivatives in s
    (s = f², ρ(s) = C² ρ₀(s / C²); scipy/optimize/_lsq/least_squares.py)."""
    z = s / C**2
    if loss == "huber":
        big = z > 1
        root = np.sqrt(np.where(big, z, 1.0))
        r0 = np.where(big, 2 * root - 1, z)
        r1 = np.where(big, 1 / root, 1.0)
        r2 = np.where(big, -0.5 / root**3, 0.0)
    elif loss == "cauchy":
        r0, r1, r2 = np.log1p(z), 1 / (1 + z), -1 / (1 + z) ** 2
    elif loss == "linear":
        r0, r1, r2 = z, np.ones_like(z), np.zeros_like(z)
    else:
        raise ValueError(f"no Newton polish for loss={loss!r}")
    return C**2 * r0, r1, r2 / C**2


def _cost(H, z, x, loss, C) -> float:
    r = z - H @ x
    return 0.5 * float(np.sum(_rho(r * r, loss, C)[0]))


def robust_fit(H, z, loss: str, f_scale: float, x0, *, max_nfev: int = 10_000,
               newton: int = 20) -> Oracle:
    """Fit ``z ≈ H x`` (H (N, n), z (N,)) with SciPy's ``loss`` and ``f_scale`` from
    ``x0``, then polish with at most ``newton`` Newton steps (see the module)."""
    H = np.asarray(H, float)
    z = np.asarray(z, float)
    res = least_squares(lambda t: z - H @ t, np.asarray(x0, float), loss=loss,
                        f_scale=f_scale, max_nfev=max_nfev, **SCIPY_TOL)
    x = res.x.copy()
    cost = _cost(H, z, x, loss, f_scale)
    steps, last = 0, 0.0
    for _ in range(newton):
        r = z - H @ x
        _, d1, d2 = _rho(r * r, loss, f_scale)
        grad = -H.T @ (d1 * r)                      # d/dx of 0.5 Σ ρ(r²)
        curv = d1 + 2 * r * r * d2                  # d²/dr² of 0.5 ρ(r²)
        hess = H.T @ (curv[:, None] * H)
        try:
            step = -cho_solve(cho_factor(hess), grad)
        except np.linalg.LinAlgError:               # not a strict minimum here: stop
            break
        trial = x + step
        trial_cost = _cost(H, z, trial, loss, f_scale)
        if not trial_cost <= cost * (1 + 1e-15) + 1e-300:
            break
        x, cost, steps, last = trial, trial_cost, steps + 1, float(np.linalg.norm(step))
        if last <= 1e-15 * (1 + float(np.linalg.norm(x))):
            break
    return Oracle(x=x, cost=cost, success=bool(res.success), newton_steps=steps, step=last)
