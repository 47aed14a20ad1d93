"""Carrying a covariance through a change of coordinates (Chapter 1).

The chapter's running example is a LiDAR return: a range ``r_range`` (metres)
and a bearing (radians) with independent Gaussian errors, wanted in the
sensor's Cartesian frame.  This module holds the pieces of that example that
no lab package provides:

=======================================  ==============================================
``polar_to_xy(r_range, bearing)``        the map itself, vectorised over returns
``jacobian_polar(r_range, bearing)``     its Jacobian, rows (x, y), columns (r, bearing)
``propagate(Sigma, J)``                  first-order transport ``J Sigma J^T``
``polar_covariance(...)``                ``diag(sigma_range^2, sigma_bearing^2)``
``rotated_covariance(...)``              the same answer as a rotated diagonal
``ellipse_axes(Sigma, k)``               semi-axes and orientation of a 2-D contour
``chi2_radius(p, m)``, ``mass_inside``   contour radius for a probability, and back
``push_through(...)``                    Monte-Carlo samples of the exact map
``sample_moments(X)``                    mean and Bessel-corrected covariance
``exact_mean_polar`` / ``exact_cov_polar``  the closed-form moments of the exact map
``kalman_gain``, ``update_naive``,
``update_joseph``                        covariance updates that keep the input dtype,
                                         for the float32 failure-mode experiments
=======================================  ==============================================

Mahalanobis distance, whitening and gating are *not* here: they live in
:mod:`nis_lab` (``nis``, ``whiten``, ``gate_batch``); the estimate-and-covariance
update in float64 is :func:`wls_lab.kalman_update`.  Nothing here forms an
explicit inverse.

Units: ranges and Cartesian coordinates in metres, angles in radians.  A
bearing standard deviation quoted in degrees must be converted before it is
passed in (Chapter 1, failure mode 2, shows what happens otherwise).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from course.validate import symmetric

__all__ = [
    "polar_to_xy", "jacobian_polar", "propagate", "polar_covariance",
    "rotated_covariance", "ellipse_axes", "chi2_radius", "mass_inside",
    "push_through", "sample_moments", "exact_mean_polar", "exact_cov_polar",
    "kalman_gain", "update_naive", "update_joseph",
]


def polar_to_xy(r_range, bearing):
    """Cartesian position of one or many polar returns.

    Parameters
    ----------
    r_range : float or array_like, shape (N,)
        Range(s), metres.
    bearing : float or array_like, shape (N,)
        Bearing(s) from the sensor's x axis, radians.

    Returns
    -------
    ndarray, shape (2,) or (N, 2), float64
        ``(r cos(bearing), r sin(bearing))`` in metres.

    Examples
    --------
    >>> polar_to_xy(10.0, math.radians(30.0)).round(4)
    array([8.6603, 5.    ])
    """
    r = np.asarray(r_range, dtype=float)
    b = np.asarray(bearing, dtype=float)
    return np.stack([r * np.cos(b), r * np.sin(b)], axis=-1)


def jacobian_polar(r_range, bearing):
    """Jacobian of :func:`polar_to_xy` at one point.

    Parameters
    ----------
    r_range : float
        Range, metres.
    bearing : float
        Bearing, radians.

    Returns
    -------
    J : ndarray, shape (2, 2), float64
        ``[[dx/dr, dx/dbearing], [dy/dr, dy/dbearing]]``.  The first column is
        dimensionless; the second is in metres per radian, which is why a
        bearing error grows with range.

    Examples
    --------
    >>> jacobian_polar(10.0, math.radians(30.0)).round(6)
    array([[ 0.866025, -5.      ],
           [ 0.5     ,  8.660254]])
    """
    c, s = math.cos(float(bearing)), math.sin(float(bearing))
    r = float(r_range)
    return np.array([[c, -r * s],
                     [s, r * c]])


def propagate(Sigma, J):
    """First-order covariance transport, ``J Sigma J^T``.

    Parameters
    ----------
    Sigma : array_like, shape (n, n)
        Covariance of the input (input units squared); symmetric to
        :data:`course.validate.SYMMETRY_RTOL`.
    J : array_like, shape (m, n)
        Jacobian of the map at the input mean (output / input units).

    Returns
    -------
    ndarray, shape (m, m)
        Covariance of the output (output units squared), symmetrised so that
        rounding cannot leave it lopsided.

    Examples
    --------
    >>> J = jacobian_polar(10.0, math.radians(30.0))
    >>> propagate(polar_covariance(0.10, math.radians(2.0)), J).round(6)
    array([[ 0.037962, -0.048431],
           [-0.048431,  0.093885]])
    """
    Sigma = symmetric(Sigma, "Sigma")
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[1] != Sigma.shape[0]:
        raise ValueError(f"J must have shape (m, {Sigma.shape[0]}); got {J.shape}")
    out = J @ Sigma @ J.T
    return 0.5 * (out + out.T)


def polar_covariance(sigma_range, sigma_bearing):
    """``diag(sigma_range^2, sigma_bearing^2)``: metres and radians.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    if sigma_range <= 0 or sigma_bearing <= 0:
        raise ValueError("standard deviations must be positive")
    return np.diag([float(sigma_range) ** 2, float(sigma_bearing) ** 2])


def rotated_covariance(r_range, bearing, sigma_range, sigma_bearing):
    """The polar covariance seen as a rotated diagonal.

    Along the beam the spread is ``sigma_range``; across it, ``r_range *
    sigma_bearing``.  Rotating ``diag(sigma_range^2, (r sigma_bearing)^2)`` by
    the bearing gives exactly what :func:`propagate` gives with
    :func:`jacobian_polar`, because that Jacobian is a rotation times
    ``diag(1, r)``.  Used as an independent cross-check.

    Returns
    -------
    ndarray, shape (2, 2), metres squared
    """
    c, s = math.cos(bearing), math.sin(bearing)
    Rot = np.array([[c, -s], [s, c]])
    D = np.diag([sigma_range ** 2, (r_range * sigma_bearing) ** 2])
    out = Rot @ D @ Rot.T
    return 0.5 * (out + out.T)


def ellipse_axes(Sigma, k=1.0):
    """Semi-axes and orientation of the contour ``d^2 = k^2`` of a 2x2 covariance.

    Parameters
    ----------
    Sigma : array_like, shape (2, 2)
        Symmetric positive semi-definite covariance.
    k : float
        Contour radius in standard deviations (1 for the 1-sigma ellipse,
        ``chi2_radius(0.95, 2)`` for the 95 % ellipse).

    Returns
    -------
    axes : ndarray, shape (2,)
        Semi-axis lengths, major first, in the units of ``sqrt(Sigma)``.
    angle : float
        Direction of the major axis from the x axis, radians in (-pi/2, pi/2].

    Examples
    --------
    >>> axes, angle = ellipse_axes([[10.0, 11.0], [11.0, 13.0]])
    >>> axes.round(3), round(math.degrees(angle), 1)
    (array([4.754, 0.631]), 48.9)
    """
    Sigma = symmetric(Sigma, "Sigma")
    if Sigma.shape != (2, 2):
        raise ValueError(f"ellipse_axes takes a 2x2 covariance; got {Sigma.shape}")
    vals, vecs = np.linalg.eigh(0.5 * (Sigma + Sigma.T))    # ascending
    vals, vecs = vals[::-1], vecs[:, ::-1]
    axes = float(k) * np.sqrt(np.maximum(vals, 0.0))
    angle = math.atan2(vecs[1, 0], vecs[0, 0])
    if angle <= -math.pi / 2:
        angle += math.pi
    elif angle > math.pi / 2:
        angle -= math.pi
    return axes, angle


def chi2_radius(p, m):
    """Radius, in standard deviations, of the contour holding probability ``p`` in ``m`` dims.

    >>> round(chi2_radius(0.95, 2), 3)
    2.448
    """
    from scipy.stats import chi2
    return float(math.sqrt(chi2.ppf(p, m)))


def prediction_radius(p, m, n):
    """Radius of the ``p`` prediction region for a new draw, mean and covariance estimated.

    From ``n`` samples in ``m`` dimensions (Hotelling):
    ``sqrt(m (n - 1) (n + 1) F_p(m, n - m) / (n (n - m)))``.

    It tends to :func:`chi2_radius` as ``n`` grows; for five samples in 2-D it is
    more than twice as large.

    >>> round(prediction_radius(0.95, 2, 5), 3)
    5.529
    """
    from scipy.stats import f
    if n <= m:
        raise ValueError(f"need more samples than dimensions; got n = {n}, m = {m}")
    return float(math.sqrt(m * (n - 1) * (n + 1) / (n * (n - m)) * f.ppf(p, m, n - m)))


def mass_inside(k, m):
    """Probability inside the contour of radius ``k`` sigma in ``m`` dimensions.

    >>> round(mass_inside(1.0, 2), 4)
    0.3935
    """
    from scipy.stats import chi2
    return float(chi2.cdf(float(k) ** 2, m))


def push_through(r_range, bearing, sigma_range, sigma_bearing, n, seed):
    """Monte-Carlo push-through of Gaussian polar errors through the exact map.

    Parameters
    ----------
    r_range, bearing : float
        Mean range (m) and bearing (rad).
    sigma_range, sigma_bearing : float
        Standard deviations, m and rad.
    n : int
        Number of samples.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, 2), float64
        Cartesian samples, metres.
    """
    rng = np.random.default_rng(seed)
    r = r_range + sigma_range * rng.standard_normal(n)
    b = bearing + sigma_bearing * rng.standard_normal(n)
    return polar_to_xy(r, b)


def sample_moments(X):
    """Sample mean and Bessel-corrected (``N - 1``) covariance of rows of ``X``.

    Parameters
    ----------
    X : array_like, shape (N, d)

    Returns
    -------
    mean : ndarray, shape (d,)
    cov : ndarray, shape (d, d)
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[0] < 2:
        raise ValueError(f"need at least two rows of shape (N, d); got {X.shape}")
    mean = X.mean(axis=0)
    D = X - mean
    return mean, D.T @ D / (X.shape[0] - 1)


def exact_mean_polar(r_range, bearing, sigma_bearing):
    """Exact mean of :func:`polar_to_xy` for a Gaussian bearing.

    ``E[cos b] = cos(bearing) exp(-sigma_bearing^2 / 2)`` (and likewise for the
    sine); the range error has zero mean and is independent, so it drops out.

    Returns
    -------
    ndarray, shape (2,), metres
    """
    shrink = math.exp(-0.5 * sigma_bearing ** 2)
    return polar_to_xy(r_range, bearing) * shrink


def exact_cov_polar(r_range, bearing, sigma_range, sigma_bearing):
    """Exact covariance of :func:`polar_to_xy` for independent Gaussian range and bearing.

    Uses ``E[r^2] = r^2 + sigma_range^2`` and the Gaussian characteristic
    function at frequencies 1 and 2:
    ``E[cos^2 b] = (1 + cos(2 bearing) e^{-2 s}) / 2`` with ``s = sigma_bearing^2``,
    and the matching sine and product terms.

    Returns
    -------
    ndarray, shape (2, 2), metres squared
    """
    s = sigma_bearing ** 2
    er2 = r_range ** 2 + sigma_range ** 2
    e2 = math.exp(-2.0 * s)
    c2, s2 = math.cos(2 * bearing), math.sin(2 * bearing)
    ecc = 0.5 * (1 + c2 * e2)
    ess = 0.5 * (1 - c2 * e2)
    ecs = 0.5 * s2 * e2
    mx, my = exact_mean_polar(r_range, bearing, sigma_bearing)
    return np.array([[er2 * ecc - mx * mx, er2 * ecs - mx * my],
                     [er2 * ecs - mx * my, er2 * ess - my * my]])


# --------------------------------------------------------------------------
# covariance updates in the caller's precision (float32 experiments)
# --------------------------------------------------------------------------

def kalman_gain(P, H, R):
    """Kalman gain ``P H^T S^-1`` by a Cholesky solve, in the dtype of ``P``.

    Parameters
    ----------
    P : ndarray, shape (n, n)
    H : ndarray, shape (m, n)
    R : ndarray, shape (m, m)

    Returns
    -------
    K : ndarray, shape (n, m), dtype of ``P``
    """
    S = H @ P @ H.T + R
    c = cho_factor(S, lower=True)
    return cho_solve(c, H @ P).T.astype(P.dtype, copy=False)


def update_naive(P, K, H):
    """Textbook covariance update ``(I - K H) P``: cheap, and fragile.

    Exact only for the optimal gain and exact arithmetic; it is a difference
    of nearly equal matrices, so rounding can leave it asymmetric or
    indefinite.  Keeps the dtype of ``P``.

    Returns
    -------
    ndarray, shape (n, n)
    """
    n = P.shape[0]
    return (np.eye(n, dtype=P.dtype) - K @ H) @ P


def update_joseph(P, K, H, R):
    """Joseph-form update ``(I - K H) P (I - K H)^T + K R K^T``, symmetrised.

    A sum of two positive semi-definite terms, and the exact covariance of
    the updated error for *any* gain ``K``, optimal or not.  Keeps the dtype
    of ``P``.  :func:`wls_lab.kalman_update` is the float64 production form.

    Returns
    -------
    ndarray, shape (n, n)
    """
    n = P.shape[0]
    A = np.eye(n, dtype=P.dtype) - K @ H
    out = A @ P @ A.T + K @ R @ K.T
    return (out + out.T) / P.dtype.type(2)
