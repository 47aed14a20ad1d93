"""Robust scale: the median absolute deviation, made consistent with sigma."""

from __future__ import annotations

from statistics import NormalDist

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["mad_sigma", "MAD_TO_SIGMA"]

# For Gaussian data the MAD converges to Phi^-1(0.75) sigma = 0.6745 sigma, so
# dividing by that quantile makes the estimate agree with sigma.  Computed,
# not typed: 1 / 0.674489... = 1.482602...
MAD_TO_SIGMA = 1.0 / NormalDist().inv_cdf(0.75)


def mad_sigma(r: ArrayLike) -> float:
    """Robust scale ``sigma_hat = 1.4826 * median(|r - median(r)|)``.

    The median absolute deviation ignores the largest half of the deviations,
    so up to half the residuals can be arbitrarily bad without moving it much.
    That is its strength and the trap: computed on residuals of a fit the
    outliers already dragged, it inherits the contamination (masking).

    Parameters
    ----------
    r : array_like, shape (N,), float64
        Residuals in measurement units; N >= 1.

    Returns
    -------
    float
        ``sigma_hat``, in the units of ``r``.  The factor is
        ``1 / Phi^-1(0.75) = 1.482602...`` (``MAD_TO_SIGMA``).

    Raises
    ------
    ValueError
        If ``r`` is not a non-empty 1-D array of finite values.

    Examples
    --------
    Residuals of the least-squares line through the four-point problem:

    >>> round(mad_sigma([-1.4, 0.7, 2.8, -2.1]), 3)
    2.076
    """
    x = np.asarray(r, dtype=float)
    if x.ndim != 1 or x.shape[0] < 1 or not np.isfinite(x).all():
        raise ValueError("r must be a non-empty 1-D array of finite values")
    from scipy.stats import norm
    dev = np.abs(x - np.median(x))
    return float(np.median(dev) / norm.ppf(0.75))
