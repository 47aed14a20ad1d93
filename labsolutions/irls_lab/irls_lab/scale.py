"""Robust scale: the median absolute deviation, made consistent with sigma."""

from __future__ import annotations

from statistics import NormalDist

import numpy as np
from numpy.typing import ArrayLike

from ._checks import as_finite

__all__ = ["mad_sigma", "MAD_TO_SIGMA"]

# For Gaussian data the MAD converges to Phi^-1(0.75) sigma = 0.6745 sigma, so
# dividing by that quantile makes the estimate agree with sigma.  Computed,
# not typed: 1 / 0.674489... = 1.482602...
MAD_TO_SIGMA = 1.0 / NormalDist().inv_cdf(0.75)


def mad_sigma(r: ArrayLike) -> float:
    """Robust scale ``sigma_hat = MAD_TO_SIGMA * median(|r - median(r)|)``.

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
        ``1 / Phi^-1(0.75) = 1.482602...``: use ``MAD_TO_SIGMA``; 1.4826 is too
        coarse (1.5e-6 relative off, and the grader compares mad_sigma to 1e-9).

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
    ### BEGIN SOLUTION
    r = as_finite(r, "residuals r", (None,))
    if r.size == 0:
        raise ValueError("mad_sigma takes a non-empty vector of residuals, shape (N,)")
    mad = np.median(np.abs(r - np.median(r)))
    return float(MAD_TO_SIGMA * mad)
    ### END SOLUTION
