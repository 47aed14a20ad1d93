"""Robust kernels: the cost rho, the influence psi = rho' and the weight w = psi / r.

Laid out the way Ceres lays out ``loss_function.h``: one kernel per block,
its three functions next to each other, each a few lines, so that the
relations between them can be checked by eye.  Every argument ``r`` is a
*whitened* residual (a count of standard deviations), and the threshold
``delta`` or width ``c`` is in the same units -- which is why 1.345 means the
same thing for a camera in pixels and a lidar in metres.

The weight is written so that ``r = 0`` needs no special case and produces no
division by zero: Huber's ``delta / max(|r|, delta)`` is 1 inside the
threshold, and Cauchy's ``1 / (1 + (r/c)^2)`` is 1 at the origin.
"""

from __future__ import annotations

import numpy as np

from ._checks import as_residuals, as_tune, scalar_or_array

__all__ = [
    "huber_rho", "huber_psi", "huber_weight",
    "cauchy_rho", "cauchy_psi", "cauchy_weight",
]


# --------------------------------------------------------------------------
# Huber (1964): quadratic core, linear tails.  Convex; psi saturates at delta.
# --------------------------------------------------------------------------

def huber_rho(r, delta):
    """Huber cost: ``r^2 / 2`` inside ``|r| <= delta``, ``delta (|r| - delta/2)`` outside.

    The ``- delta/2`` makes the two branches meet at ``|r| = delta`` with the
    same value and the same slope, so the cost is convex and once
    differentiable.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), in standard deviations (dimensionless).
    delta : float
        Threshold between the quadratic and linear branches, in the same
        units as ``r``; must be positive.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        The cost of each residual (dimensionless).

    Raises
    ------
    ValueError
        If ``delta`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> huber_rho([0.5, 2.0, 10.0], 1.0)
    array([0.125, 1.5  , 9.5  ])
    """
    ### BEGIN SOLUTION
    d = as_tune(delta, "delta")
    x = as_residuals(r)
    a = np.abs(x)
    out = np.where(a <= d, 0.5 * x * x, d * (a - 0.5 * d))
    return scalar_or_array(out, r)
    ### END SOLUTION


def huber_psi(r, delta):
    """Huber influence ``psi = rho'``: ``r`` inside the threshold, ``delta sign(r)`` outside.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    delta : float
        Positive threshold, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        The pull of each residual on the fit; bounded by ``delta``.

    Raises
    ------
    ValueError
        If ``delta`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> huber_psi([-10.0, 0.5, 2.0], 1.0)
    array([-1. ,  0.5,  1. ])
    """
    ### BEGIN SOLUTION
    d = as_tune(delta, "delta")
    out = np.clip(as_residuals(r), -d, d)
    return scalar_or_array(out, r)
    ### END SOLUTION


def huber_weight(r, delta):
    """Huber IRLS weight ``w = psi / r = min(1, delta / |r|)``, with ``w(0) = 1``.

    Computed as ``delta / max(|r|, delta)``: no branch on ``r == 0`` and no
    division by zero, because the divisor is never below ``delta``.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    delta : float
        Positive threshold, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        Weights in ``(0, 1]``: 1 inside the threshold, decaying like
        ``1/|r|`` outside.

    Raises
    ------
    ValueError
        If ``delta`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> huber_weight([0.0, 0.5, 2.0, 10.0], 1.0)
    array([1. , 1. , 0.5, 0.1])
    """
    ### BEGIN SOLUTION
    d = as_tune(delta, "delta")
    out = d / np.maximum(np.abs(as_residuals(r)), d)
    return scalar_or_array(out, r)
    ### END SOLUTION


# --------------------------------------------------------------------------
# Cauchy (Lorentzian): logarithmic tails.  Non-convex; psi redescends to 0.
# --------------------------------------------------------------------------

def cauchy_rho(r, c):
    """Cauchy cost ``(c^2 / 2) log(1 + (r/c)^2)``.

    Grows only logarithmically, so a gross outlier adds little cost -- and
    the total cost is no longer convex.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    c : float
        Kernel width, same units as ``r``; must be positive.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``

    Raises
    ------
    ValueError
        If ``c`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> cauchy_rho([0.5, 2.0, 10.0], 1.0).round(4)
    array([0.1116, 0.8047, 2.3076])
    """
    ### BEGIN SOLUTION
    w = as_tune(c, "c")
    u = as_residuals(r) / w
    out = 0.5 * w * w * np.log1p(u * u)        # log1p keeps digits for small r
    return scalar_or_array(out, r)
    ### END SOLUTION


def cauchy_psi(r, c):
    """Cauchy influence ``psi = r / (1 + (r/c)^2)``: peaks at ``|r| = c``, then falls.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    c : float
        Positive kernel width, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        The pull of each residual; its largest magnitude is ``c / 2``, at
        ``|r| = c``, and it decays like ``c^2 / r`` in the tails.

    Raises
    ------
    ValueError
        If ``c`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> cauchy_psi([0.5, 1.0, 2.0, 10.0], 1.0).round(5)
    array([0.4    , 0.5    , 0.4    , 0.09901])
    """
    ### BEGIN SOLUTION
    w = as_tune(c, "c")
    x = as_residuals(r)
    u = x / w
    out = x / (1.0 + u * u)
    return scalar_or_array(out, r)
    ### END SOLUTION


def cauchy_weight(r, c):
    """Cauchy IRLS weight ``w = psi / r = 1 / (1 + (r/c)^2)``, with ``w(0) = 1``.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    c : float
        Positive kernel width, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        Weights in ``(0, 1]``.

    Raises
    ------
    ValueError
        If ``c`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    The consensus-start residuals of the four-point line, (0, 0, 0, -7):

    >>> cauchy_weight([0.0, 0.0, 0.0, -7.0], 1.0)
    array([1.  , 1.  , 1.  , 0.02])
    """
    ### BEGIN SOLUTION
    w = as_tune(c, "c")
    u = as_residuals(r) / w
    out = 1.0 / (1.0 + u * u)
    return scalar_or_array(out, r)
    ### END SOLUTION


# --------------------------------------------------------------------------
# Plain least squares, so that instruments can compare against it, and the
# name -> functions table the fitting code uses (given, not graded).
# --------------------------------------------------------------------------

def _l2_rho(r, tune=None):
    x = as_residuals(r)
    return scalar_or_array(0.5 * x * x, r)


def _l2_psi(r, tune=None):
    return scalar_or_array(as_residuals(r) * 1.0, r)


def _l2_weight(r, tune=None):
    return scalar_or_array(np.ones_like(as_residuals(r)), r)


KERNELS = {
    "l2": (_l2_rho, _l2_psi, _l2_weight),
    "huber": (huber_rho, huber_psi, huber_weight),
    "cauchy": (cauchy_rho, cauchy_psi, cauchy_weight),
}


def kernel_functions(kernel):
    """``(rho, psi, weight)`` for a kernel name: ``"l2"``, ``"huber"`` or ``"cauchy"``."""
    if not isinstance(kernel, str) or kernel.lower() not in KERNELS:
        raise ValueError(f"kernel must be one of {sorted(KERNELS)}; got {kernel!r}")
    return KERNELS[kernel.lower()]
