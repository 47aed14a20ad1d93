"""A robust kernel applied to the norm of a whole residual block (Ceres, GTSAM).

Ceres' ``LossFunction`` acts on the squared norm ``s = ||f||^2`` of everything a
residual block returns, and GTSAM's ``noiseModel::Robust`` on the norm of the
whitened block: for a 2-D reprojection error the kernel sees one number, the
length of the 2-vector, not each component.  With a whitened Gaussian block
``e ~ N(0, I_d)`` that length is chi-distributed with ``d`` degrees of freedom,
so a threshold tuned for one dimension is not the same tuning in ``d``.

For a radially symmetric M-estimator of a ``d``-vector location,
``psi(e) = w(r) e`` with ``r = ||e||``, the sandwich formula gives the
asymptotic covariance ``A^-1 B A^-1`` with ``B = E[r^2 w^2] / d * I`` and
``A = E[w + r w'(r) / d] * I`` (using ``E[e e^T | r] = r^2 I / d``), so the
efficiency against least squares (``w = 1``, covariance ``I``) is

    eff = (E[w(r)] + E[r w'(r)] / d)^2 / (E[r^2 w(r)^2] / d).

For Huber on the norm, ``w = min(1, delta / r)``, every term has a closed
form in chi-square distribution functions except ``E[1/r; r > delta]``,
which is integrated.  At ``d = 1`` this is Huber's (1964) efficiency.
"""

from __future__ import annotations

import math

from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.stats import chi, chi2

__all__ = ["block_huber_efficiency", "block_huber_delta"]


def _check(delta: float, d: int) -> tuple[float, int]:
    if isinstance(d, bool) or int(d) != d or d < 1:
        raise ValueError(f"block dimension must be a positive integer, got {d!r}")
    delta = float(delta)
    if not (math.isfinite(delta) and delta > 0):
        raise ValueError(f"delta must be positive and finite, got {delta!r}")
    return delta, int(d)


def block_huber_efficiency(delta: float, d: int) -> float:
    """Efficiency of Huber applied to the norm of a whitened ``d``-dimensional block.

    Parameters
    ----------
    delta : float
        The threshold on ``||e||`` in whitened units (Ceres' ``HuberLoss(a)``
        has ``delta = a``; GTSAM's ``mEstimator::Huber(k)`` has ``delta = k``).
    d : int
        The block's dimension (2 for a reprojection error).

    Returns
    -------
    float
        The asymptotic efficiency at the standard normal, in (0, 1].

    Examples
    --------
    >>> round(block_huber_efficiency(1.345, 1), 4)
    0.95
    >>> round(block_huber_efficiency(1.345, 2), 3)
    0.934
    """
    delta, d = _check(delta, d)
    p_in = chi2.cdf(delta * delta, d)                       # P(r <= delta)
    # E[r^2; r <= delta] = d * F_{d+2}(delta^2) for a chi-square with d degrees of freedom
    second_in = d * chi2.cdf(delta * delta, d + 2)
    inv_out = quad(lambda r: chi.pdf(r, d) / r, delta, math.inf, epsabs=1e-14, epsrel=1e-12)[0]
    slope = p_in + delta * inv_out * (1.0 - 1.0 / d)        # E[w] + E[r w'] / d
    power = (second_in + delta * delta * (1.0 - p_in)) / d  # E[r^2 w^2] / d
    return float(slope * slope / power)


def block_huber_delta(d: int, target: float = 0.95) -> float:
    """The threshold at which :func:`block_huber_efficiency` equals ``target`` (``brentq``).

    Efficiency rises with ``delta`` (from 0 towards 1), so the root is unique.

    >>> round(block_huber_delta(1), 3)
    1.345
    """
    _check(1.0, d)
    if not 0.0 < target < 1.0:
        raise ValueError(f"target efficiency must be in (0, 1), got {target!r}")
    return float(brentq(lambda t: block_huber_efficiency(t, d) - target, 0.05, 50.0,
                        xtol=1e-12))
