"""The fitting bench of Chapter 4 as the practice drills use it.

Nothing here estimates anything: the points, the fits, the kernels, the
shares and the basin instruments are ``irls_lab``'s, the course's one
implementation.  What this module holds is the drills' own choices: which
data a question uses (the lab's frozen fourteen points, the same points with
the outlier moved, fresh clean draws at the bench's noise level) and how the
lesson ran its solves (raw residuals, i.e. scale 1; Cauchy warm-started from
Huber with delta = 1; the basin check's two starts; the lesson's 40-sweep cap).
"""

from __future__ import annotations

import numpy as np

import irls_lab as il

X, Z = il.bench_points()
H = il.line_design(X)
OUTLIER = il.BENCH_OUTLIER
NOISE_SIGMA = 0.35            # the bench's noise level (Chapter 4, Experiment 5)
TRUE_LINE = (1.0, 2.0)        # the bench's points scatter about z = 1 + 2x
SWEEPS, TOL = 500, 1e-13      # every bench fit of a drill runs to convergence


def with_outlier_at(y: float) -> np.ndarray:
    """The bench's measurements with the outlier moved to height ``y``."""
    z = Z.copy()
    z[OUTLIER] = y
    return z


def fit(z, kernel: str, tune: float, theta0=None) -> np.ndarray:
    """A converged IRLS line fit on raw residuals (scale 1), as the bench runs it."""
    out = il.irls(H, z, kernel, tune, theta0=theta0, scale=1.0, iters=SWEEPS, tol=TOL)
    if not out.converged:
        raise RuntimeError(f"{kernel} IRLS (tune {tune:g}) did not converge in {out.sweeps} sweeps")
    return out.theta


def ols(z=Z) -> np.ndarray:
    return il.weighted_lstsq(H, z, np.ones(len(z)))


def huber_fit(z=Z, delta: float = 1.0) -> np.ndarray:
    return fit(z, "huber", delta)


def cauchy_fit(z=Z, c: float = 1.0) -> np.ndarray:
    """Cauchy IRLS warm-started from the Huber fit with delta = 1, like the bench."""
    return fit(z, "cauchy", c, theta0=huber_fit(z, 1.0))


def residuals(z, theta) -> np.ndarray:
    return np.asarray(z, dtype=float) - H @ theta


def outlier_share(z, theta, kernel: str, tune: float = 1.0) -> float:
    """The outlier's share of the intercept's pull (column 0 of the lab's shares)."""
    return float(il.shares(H, z, theta, kernel, tune)[OUTLIER, 0])


def clean_mean_weights(delta: float, draws: int, seed: int, iters: int = 10_000,
                       tol: float = 1e-12) -> np.ndarray:
    """Mean Huber IRLS weight, one value per clean noise draw.

    Each draw is fourteen fresh Gaussian residuals (sigma ``NOISE_SIGMA``)
    about the bench's true line at the bench's abscissae, fitted by the lab's
    Huber IRLS (fixed ``delta`` on raw residuals, least-squares start) -- all
    draws at once, by ``irls_batch``; the statistic is sum(w)/N at each
    converged fit.
    """
    out = il.irls_batch(H, clean_draws(draws, seed), "huber", delta, scale=1.0, iters=iters,
                        tol=tol)
    if not np.all(out.converged):
        d = int(np.flatnonzero(~out.converged)[0])
        raise RuntimeError(f"clean draw {d}: Huber IRLS did not converge in {iters} sweeps")
    return out.w.mean(axis=1)


def clean_draws(draws: int, seed: int) -> np.ndarray:
    """``draws`` fresh clean data sets, (draws, 14): the true line plus Gaussian noise."""
    rng = np.random.default_rng(seed)
    a, b = TRUE_LINE
    return a + b * X + NOISE_SIGMA * rng.standard_normal((draws, X.size))


def basin_starts() -> tuple[np.ndarray, np.ndarray]:
    """The two starts of the lesson's basin check: the Huber fit (delta = 1) and
    the line through the outlier and its right-hand neighbour."""
    return huber_fit(Z, 1.0), il.two_point_line(X, Z, OUTLIER, OUTLIER + 1)


def basin_fold(c_seed: float = 0.5) -> tuple[float, np.ndarray]:
    """Where the outlier line's basin of the Cauchy cost ends, seeded at ``c_seed``
    (where the two starts must still find two basins)."""
    huber, cold = basin_starts()
    if not il.basin_gap(H, Z, c_seed, huber, cold).gap > 1e-3:
        raise ValueError(f"no second basin at c = {c_seed}: cannot seed the search")
    return il.basin_fold(H, Z, cold, c_seed)


def start_boundary() -> float:
    """Converged bisection: the width below which the two starts find two basins."""
    return il.basin_boundary(H, Z, *basin_starts(), lo=0.2, hi=1.5)


def capped_boundary(sweeps: int = 40, lo: float = 0.2, hi: float = 1.5, gap: float = 1e-3,
                    xtol: float = 1e-6) -> float:
    """The lesson's procedure: bisect on the two-start gap with every Cauchy solve
    stopped after ``sweeps`` sweeps.  (``basin_boundary`` rightly refuses an
    unconverged solve, so the lesson's bisection is spelled out on ``basin_gap``.)"""
    starts = basin_starts()
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        split = il.basin_gap(H, Z, mid, *starts, iters=sweeps).gap > gap
        lo, hi = (mid, hi) if split else (lo, mid)
    return 0.5 * (lo + hi)
