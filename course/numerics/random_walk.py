"""The scalar Kalman filter of a random walk observed directly (Chapter 0).

The model behind the opening figure and the Overconfidence Meter::

    x[k] = x[k-1] + w[k],   w[k] ~ N(0, q)        (what the filter assumes)
    z[k] = x[k] + v[k],     v[k] ~ N(0, r)

One predict-update step is ``P_prior = P + q``, ``S = P_prior + r``,
``K = P_prior / S``, ``x_hat += K (z - x_hat)``, ``P = (1 - K) P_prior``.  The
covariance recursion does not see the data, so it is run once and shared by
every run in a batch; only the estimates are vectorised over runs.  This is
the one implementation of that loop: the figure and the meter both call it,
with their own truth and their own (possibly wrong) ``q`` and ``r``.

The general, matrix, Joseph-form update a lab asks for is
:func:`wls_lab.kalman_update`; this scalar filter is chapter-only numerics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from course.validate import positive_float

__all__ = ["RandomWalkRun", "random_walk_filter", "steady_state_posterior"]


@dataclass(frozen=True)
class RandomWalkRun:
    """What the filter believed and did at every step.

    Attributes
    ----------
    x_hat : ndarray of float64, shape (..., K)
        Posterior estimate after each update (state units).
    y : ndarray of float64, shape (..., K)
        Innovation ``z[k] - x_hat[k-1]`` (state units).
    P : ndarray of float64, shape (K,)
        Posterior variance the filter claims after each update (units squared).
    S : ndarray of float64, shape (K,)
        Innovation variance the filter claims (units squared).
    gain : ndarray of float64, shape (K,)
        Kalman gain of each update (dimensionless).
    """

    x_hat: np.ndarray
    y: np.ndarray
    P: np.ndarray
    S: np.ndarray
    gain: np.ndarray


def steady_state_posterior(q: float, r: float) -> float:
    """Posterior variance of the scalar random-walk filter in steady state.

    The prior variance solves ``Pm = Pm r / (Pm + r) + q``, i.e.
    ``Pm^2 - q Pm - q r = 0``; the posterior is ``Pm r / (Pm + r)``.

    Examples
    --------
    >>> P = steady_state_posterior(0.1, 1.0)
    >>> round(P, 6)
    0.270156
    >>> run = random_walk_filter(np.zeros(3), 0.1, 1.0, P)     # stays put
    >>> bool(np.allclose(run.P, P))
    True
    """
    q, r = positive_float(q, "q"), positive_float(r, "r")
    Pm = 0.5 * (q + math.sqrt(q * q + 4.0 * q * r))
    return Pm * r / (Pm + r)


def random_walk_filter(z, q: float, r: float, P0: float, x0=0.0) -> RandomWalkRun:
    """Run the scalar random-walk Kalman filter over measurements ``z``.

    Parameters
    ----------
    z : array_like, shape (K,) or (runs, K), float64
        Measurements, one row per independent run (state units).
    q : float
        Process-noise variance per step the filter *assumes* (units squared).
    r : float
        Measurement variance the filter assumes (units squared).
    P0 : float
        Variance of the initial estimate (units squared), before the first predict.
    x0 : float or array_like, shape () or (runs,)
        Initial estimate(s).

    Returns
    -------
    RandomWalkRun

    Examples
    --------
    One update from a vague prior lands next to the measurement:

    >>> run = random_walk_filter([2.0], q=0.0 + 1e-12, r=1.0, P0=1e6)
    >>> round(float(run.x_hat[0]), 4), round(float(run.P[0]), 4)
    (2.0, 1.0)
    """
    Z = np.asarray(z, dtype=float)
    if Z.ndim not in (1, 2) or Z.shape[-1] == 0:
        raise ValueError(f"z must have shape (K,) or (runs, K) with K >= 1; got {Z.shape}")
    q, r = positive_float(q, "q"), positive_float(r, "r")
    P = positive_float(P0, "P0")
    x_hat = np.broadcast_to(np.asarray(x0, dtype=float), Z.shape[:-1]).astype(float)
    K_steps = Z.shape[-1]
    X = np.empty_like(Z)
    Y = np.empty_like(Z)
    Ps, Ss, gains = np.empty(K_steps), np.empty(K_steps), np.empty(K_steps)
    for k in range(K_steps):
        P_prior = P + q
        S = P_prior + r
        gain = P_prior / S
        y = Z[..., k] - x_hat
        x_hat = x_hat + gain * y
        P = (1.0 - gain) * P_prior
        X[..., k], Y[..., k] = x_hat, y
        Ps[k], Ss[k], gains[k] = P, S, gain
    return RandomWalkRun(x_hat=X, y=Y, P=Ps, S=Ss, gain=gains)
