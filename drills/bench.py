"""The fitting bench of Chapter 4, as numbers: a straight-line robust fit.

The lesson freezes the fourteen points of the bench (its "throw one outlier"
preset: the point at index 6 pulled far below the line y = 1 + 2x) to four
decimals.  Every practice-drill answer about shares of pull, the frozen Huber
offset and the Cauchy second basin is computed here from those points.

The fits are two-parameter weighted least squares, theta = (a, b) for
y = a + b x.  Each weighted solve is a 2x2 system solved through
``numpy.linalg.solve`` on the normal matrix (a factorisation, never an
inverse).  The ``irls_lab`` reference package is written on another branch,
so the kernels live here, small and local.
"""

from __future__ import annotations

import numpy as np

# The fourteen bench points as the lesson freezes them, to four decimals: x is
# fourteen even steps over [0, 10]; y is stored in units of 1e-4.
BENCH_X = np.round(np.linspace(0.0, 10.0, 14), 4)
BENCH_Y = 1e-4 * np.array([19658, 25146, 37458, 56427, 71057, 90134, -30243,
                           113434, 127725, 153868, 168053, 183178, 192894, 210286])
OUTLIER = 6           # index of the dragged point
NOISE_SIGMA = 0.35    # the bench's noise level (Chapter 4, Experiment 5)


def design(x):
    """Design matrix (N, 2) of the line y = a + b x."""
    x = np.asarray(x, dtype=float)
    return np.column_stack([np.ones_like(x), x])


def wfit(x, y, w):
    """Weighted least-squares line: solve (H^T W H) theta = H^T W y."""
    H = design(x)
    Hw = H * np.asarray(w, dtype=float)[:, None]
    return np.linalg.solve(H.T @ Hw, Hw.T @ np.asarray(y, dtype=float))


def residuals(x, y, theta):
    return np.asarray(y, float) - (theta[0] + theta[1] * np.asarray(x, float))


# ------------------------------------------------------------------ kernels
def huber_psi(r, delta):
    return np.clip(r, -delta, delta)


def huber_weight(r, delta):
    a = np.abs(r)
    return np.where(a <= delta, 1.0, delta / np.maximum(a, 1e-300))


def huber_rho(r, delta):
    a = np.abs(r)
    return np.where(a <= delta, 0.5 * r * r, delta * (a - 0.5 * delta))


def cauchy_psi(r, c):
    return r / (1.0 + (r / c) ** 2)


def cauchy_weight(r, c):
    q = np.asarray(r) / c
    return 1.0 / (1.0 + q * q)


def cauchy_rho(r, c):
    return 0.5 * c * c * np.log1p((r / c) ** 2)


# --------------------------------------------------------------------- fits
def ols(x, y):
    return wfit(x, y, np.ones(len(x)))


def irls(x, y, weight, tune, theta0=None, sweeps=500, tol=1e-13):
    """IRLS for a line with a fixed kernel width; returns theta at convergence."""
    theta = ols(x, y) if theta0 is None else np.asarray(theta0, dtype=float)
    for _ in range(sweeps):
        new = wfit(x, y, weight(residuals(x, y, theta), tune))
        if np.max(np.abs(new - theta)) < tol:
            return new
        theta = new
    return theta


def huber_fit(x, y, delta=1.0):
    return irls(x, y, huber_weight, delta)


def cauchy_fit(x, y, c=1.0, theta0=None):
    """Cauchy IRLS, warm-started from the Huber fit (delta = 1) like the bench."""
    if theta0 is None:
        theta0 = huber_fit(x, y, 1.0)
    return irls(x, y, cauchy_weight, c, theta0)


def cauchy_cost(x, y, theta, c):
    return float(np.sum(cauchy_rho(residuals(x, y, theta), c)))


# -------------------------------------------------------------- instruments
def intercept_shares(x, y, theta, psi):
    """|psi_k| / sum |psi_i|: each point's share of the intercept pull."""
    p = np.abs(psi(residuals(x, y, theta)))
    return p / p.sum()


def frozen_offset(x, k, delta):
    """Where the Huber fit settles once |r_k| > delta, relative to the
    inlier-only fit: -delta * H^-1 [1, x_k], by a solve (no inverse)."""
    keep = np.ones(len(x), bool)
    keep[k] = False
    A = design(np.asarray(x)[keep])
    H = A.T @ A
    arm = np.array([1.0, x[k]])
    return -delta * np.linalg.solve(H, arm), H


def outlier_line(x, y, k=OUTLIER):
    """The line through point k and its right-hand neighbour: the start a
    contaminated two-point sample would hand the Cauchy solve."""
    b = (y[k + 1] - y[k]) / (x[k + 1] - x[k])
    return np.array([y[k] - b * x[k], b])


def basin_gap(x, y, c, k=OUTLIER, sweeps=500):
    """Relative gap between the Cauchy costs from the Huber start and from the
    outlier line, each run for at most ``sweeps`` IRLS sweeps."""
    th_a = irls(x, y, cauchy_weight, c, huber_fit(x, y, 1.0), sweeps=sweeps, tol=1e-12)
    th_b = irls(x, y, cauchy_weight, c, outlier_line(x, y, k), sweeps=sweeps, tol=1e-12)
    Ja, Jb = cauchy_cost(x, y, th_a, c), cauchy_cost(x, y, th_b, c)
    return abs(Ja - Jb) / min(Ja, Jb)


def bisect_basin_gap(x=BENCH_X, y=BENCH_Y, k=OUTLIER, sweeps=40, lo=0.2, hi=1.5,
                     gap=1e-3, steps=50):
    """The lesson's procedure: bisect on the two-start cost gap, each solve
    capped at ``sweeps`` IRLS sweeps."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if basin_gap(x, y, mid, k, sweeps) > gap:
            lo = mid
        else:
            hi = mid
    return lo


def _cauchy_stationarity(v, x, y):
    """Gradient of the Cauchy cost in (a, b) and the determinant of its
    Hessian, as functions of (a, b, c)."""
    a, b, c = v
    r = y - (a + b * x)
    q = (r / c) ** 2
    psi = r / (1.0 + q)
    dpsi = (1.0 - q) / (1.0 + q) ** 2
    Hs = np.array([[dpsi.sum(), (dpsi * x).sum()], [(dpsi * x).sum(), (dpsi * x * x).sum()]])
    return [psi.sum(), (psi * x).sum(), float(np.linalg.det(Hs))]


def second_basin_threshold(x=BENCH_X, y=BENCH_Y, k=OUTLIER, c_seed=0.5):
    """Kernel width at which the outlier's basin of the Cauchy cost disappears.

    A local minimum ceases to exist where it merges with a saddle: there the
    gradient vanishes *and* the Hessian is singular.  Three equations in
    (a, b, c), solved from the local minimum found at ``c_seed`` by IRLS from
    the outlier line.  Returns (c_star, a_star, b_star).
    """
    from scipy.optimize import fsolve

    th = irls(x, y, cauchy_weight, c_seed, outlier_line(x, y, k), sweeps=200000)
    good = cauchy_fit(x, y, c_seed)
    if np.max(np.abs(th - good)) < 1e-3:
        raise ValueError(f"no second basin at c = {c_seed}: cannot seed the search")
    sol, _, ier, msg = fsolve(_cauchy_stationarity, [th[0], th[1], c_seed],
                              args=(np.asarray(x, float), np.asarray(y, float)),
                              full_output=True, xtol=1e-13)
    if ier != 1:
        raise RuntimeError(f"saddle-node search did not converge: {msg}")
    return float(sol[2]), float(sol[0]), float(sol[1])


def clean_weight_ensemble(delta, draws=4000, sigma=NOISE_SIGMA, seed=2024, x=BENCH_X):
    """Mean Huber IRLS weight on clean line data, one value per noise draw.

    Each draw is fourteen fresh Gaussian residuals around y = 1 + 2x at the
    bench's noise level, fitted by Huber IRLS (fixed delta) from an OLS start;
    the statistic is sum(w)/N at the converged fit.  Vectorised over draws.
    """
    rng = np.random.default_rng(seed)
    x = np.asarray(x, float)
    Y = 1.0 + 2.0 * x + sigma * rng.standard_normal((draws, x.size))
    H = design(x)
    W = np.ones_like(Y)
    theta = None
    for _ in range(200):
        Hw = H[None, :, :] * W[:, :, None]                 # (D, N, 2)
        A = np.einsum("dni,nj->dij", Hw, H)                 # (D, 2, 2)
        b = np.einsum("dni,dn->di", Hw, Y)                  # (D, 2)
        new = np.linalg.solve(A, b[:, :, None])[:, :, 0]
        if theta is not None and np.max(np.abs(new - theta)) < 1e-12:
            theta = new
            break
        theta = new
        W = huber_weight(Y - theta @ H.T, delta)
    W = huber_weight(Y - theta @ H.T, delta)
    return W.mean(axis=1), theta
