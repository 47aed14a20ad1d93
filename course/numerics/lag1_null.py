"""The exact small-sample null distribution of the lag-1 autocorrelation (Chapter 0).

For a zero-mean Gaussian white sequence ``y`` of length N the statistic
``nis_lab.whiteness`` computes (not mean-corrected),

    rho1 = sum_{k>=1} y_k y_{k-1} / sum_k y_k^2 = y^T A y / y^T y,

with ``A`` the N x N matrix holding 1/2 on its first off-diagonals, is a
ratio of quadratic forms in independent standard normals.  Its law does not
depend on the noise variance, and

    P(rho1 >= c) = P(y^T (A - c I) y >= 0) = P(sum_j (lambda_j - c) z_j^2 >= 0),

where ``lambda_j = cos(j pi / (N + 1))`` are the eigenvalues of ``A``.  That
is the tail of a weighted sum of chi-square(1) variables, which Imhof's
(1961) inversion formula gives as a one-dimensional integral:

    P(Q > 0) = 1/2 + (1/pi) int_0^inf sin(theta(u)) / (u rho(u)) du,
    theta(u) = 1/2 sum_j arctan(w_j u),   rho(u) = prod_j (1 + w_j^2 u^2)^(1/4).

The Bartlett band ``1.96/sqrt(N)`` is the large-N approximation to the
quantiles of this law; at N = 8 it is far too wide.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from course.validate import in_range, positive_int

__all__ = ["lag1_eigenvalues", "lag1_tail", "lag1_two_sided_p", "lag1_critical"]


def lag1_eigenvalues(N: int) -> np.ndarray:
    """Eigenvalues ``cos(j pi / (N + 1))``, j = 1..N, of the lag-1 form ``A`` (shape (N,))."""
    N = positive_int(N, "N")
    return np.cos(np.arange(1, N + 1) * math.pi / (N + 1))


def lag1_tail(c: float, N: int) -> float:
    """``P(rho1 >= c)`` for N zero-mean Gaussian white samples, by Imhof's formula.

    Parameters
    ----------
    c : float
        Threshold, in (-1, 1).
    N : int
        Sequence length (at least 2).

    Returns
    -------
    float
        The upper-tail probability.

    Examples
    --------
    At N = 2, rho1 = sin(2 phi)/2 with phi uniform, so P(rho1 >= 1/4) = 1/3:

    >>> round(lag1_tail(0.25, 2), 10)
    0.3333333333
    """
    c = in_range(c, "c", -1.0, 1.0)
    N = positive_int(N, "N", minimum=2)
    w = lag1_eigenvalues(N) - c

    def integrand(u: float) -> float:
        theta = 0.5 * np.arctan(w * u).sum()
        # 1 / (u rho) through logs: rho's product of N factors overflows at large N and u,
        # where the integrand is simply 0 (exp of a large negative number underflows to 0)
        log_rho = 0.25 * float(np.log1p((w * u) ** 2).sum())
        return math.sin(theta) * math.exp(-math.log(u) - log_rho)

    value, _ = quad(integrand, 0.0, np.inf, limit=400, epsabs=1e-12, epsrel=1e-10)
    return float(0.5 + value / math.pi)


def lag1_two_sided_p(c: float, N: int) -> float:
    """``P(|rho1| >= |c|)``; the law is symmetric, so this is twice the upper tail."""
    return 2.0 * lag1_tail(abs(c), N)


def lag1_critical(N: int, alpha: float = 0.05) -> float:
    """The exact two-sided critical value: ``P(|rho1| >= c) = alpha``."""
    alpha = in_range(alpha, "alpha", 0.0, 1.0)
    return float(brentq(lambda c: lag1_two_sided_p(c, N) - alpha, 1e-9,
                        float(lag1_eigenvalues(N)[0]) - 1e-9, xtol=1e-12))
