"""The fitting bench of Chapter 4 as the practice drills use it.

The bench itself -- its data, presets, solve settings (raw residuals, i.e.
scale 1, run to convergence; Cauchy warm-started from Huber with delta = 1),
its clean-draw generator and its basin instruments -- is one model,
:mod:`course.sims.fitting_bench`, which Chapter 4 and the browser bench use too;
every estimate in it is ``irls_lab``'s.  This module only names the pieces the
drills ask about, so the drills and the chapter cannot disagree.
"""

from __future__ import annotations

import numpy as np

import irls_lab as il
from course.sims import fitting_bench as fb

X, Z = fb.preset_points("throw_one_outlier")
H = il.line_design(X)
OUTLIER = fb.MID_POINT
NOISE_SIGMA = fb.NOISE_SIGMA      # the bench's noise level (Chapter 4, Experiment 5)
TRUE_LINE = fb.TRUE_LINE          # the bench's points scatter about z = 1 + 2x
SWEEPS, TOL = fb.SWEEPS, fb.TOL   # every bench fit of a drill runs to convergence
clean_draws = fb.clean_draws      # fresh clean data sets, (draws, 14)


def with_outlier_at(y: float) -> np.ndarray:
    """The bench's measurements with the outlier moved to height ``y``."""
    z = Z.copy()
    z[OUTLIER] = y
    return z


def fit(z, kernel: str, tune: float, theta0=None) -> np.ndarray:
    """A converged IRLS line fit on raw residuals (scale 1), as the bench runs it."""
    out = fb.solve(H, z, kernel, tune, theta0)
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


def clean_mean_weights(delta: float, draws: int, seed: int) -> np.ndarray:
    """Mean Huber IRLS weight sum(w)/N at the converged fit, one value per clean draw
    (the bench's generator; all draws at once by ``irls_batch``)."""
    return fb.clean_fits(delta, draws, seed)["mean_weight"]


def basin_starts() -> tuple[np.ndarray, np.ndarray]:
    """The two starts of the lesson's basin check: the Huber fit (delta = 1) and
    the line through the outlier and its right-hand neighbour."""
    return fb.basin_starts()


def basin_fold(c_seed: float = 0.5) -> tuple[float, np.ndarray]:
    """Where the outlier line's basin of the Cauchy cost ends, seeded at ``c_seed``."""
    return fb.fold(c_seed)


def start_boundary() -> float:
    """Converged bisection: the width below which the two starts find two basins."""
    return fb.capped_boundary(sweeps=SWEEPS, xtol=1e-5)


def capped_boundary(sweeps: int = 40, lo: float = 0.2, hi: float = 1.5, gap: float = 1e-3,
                    xtol: float = 1e-6) -> float:
    """The lesson's procedure: bisect on the two-start gap with every Cauchy solve
    stopped after ``sweeps`` sweeps."""
    return fb.capped_boundary(sweeps, lo=lo, hi=hi, gap=gap, xtol=xtol)
