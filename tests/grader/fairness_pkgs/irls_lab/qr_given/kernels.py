"""Robust kernels: the cost rho, the influence psi = rho', its slope psi' and the weight psi / r.

Laid out the way Ceres lays out ``loss_function.h``: one kernel per block,
its functions next to each other, each a few lines, so that the relations
between them can be checked by eye, and one :class:`Kernel` record per
kernel that gathers them with the kernel's properties.  Every argument ``r`` is a
*whitened* residual (a count of standard deviations), and the threshold
``delta`` or width ``c`` is in the same units -- which is why 1.345 means the
same thing for a camera in pixels and a lidar in metres.

The weight is written so that ``r = 0`` needs no special case and produces no
division by zero: Huber's ``delta / max(|r|, delta)`` is 1 inside the
threshold, and Cauchy's ``1 / (1 + (r/c)^2)`` is 1 at the origin.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import as_residuals, as_tune, scalar_or_array

__all__ = [
    "huber_rho", "huber_psi", "huber_weight", "huber_dpsi",
    "cauchy_rho", "cauchy_psi", "cauchy_weight", "cauchy_dpsi",
    "Kernel", "L2", "HUBER", "CAUCHY", "KERNELS", "get_kernel",
]

#: What a kernel function returns: a float for a scalar residual, else an array of its shape.
Value = float | NDArray[np.float64]


# --------------------------------------------------------------------------
# Huber (1964): quadratic core, linear tails.  Convex; psi saturates at delta.
# --------------------------------------------------------------------------

def huber_rho(r: ArrayLike, delta: float) -> Value:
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
    d = as_tune(delta, "delta")
    a = np.abs(as_residuals(r))
    out = np.where(a <= d, 0.5 * a * a, d * (a - 0.5 * d))
    return scalar_or_array(out, r)


def huber_psi(r: ArrayLike, delta: float) -> Value:
    """Huber influence ``psi = rho'``: ``r`` inside the threshold, ``delta sign(r)`` outside.

    A residual's pull on the fit grows with it up to ``delta`` and then
    stays there: bounded influence, however far the point lies.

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
    d = as_tune(delta, "delta")
    return scalar_or_array(np.clip(as_residuals(r), -d, d), r)


def huber_weight(r: ArrayLike, delta: float) -> Value:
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
    d = as_tune(delta, "delta")
    return scalar_or_array(d / np.maximum(np.abs(as_residuals(r)), d), r)


def huber_dpsi(r: ArrayLike, delta: float) -> Value:
    """Slope of Huber's influence, ``psi' = rho''``: 1 inside ``|r| <= delta``, 0 outside (given).

    ``psi`` has a corner at ``|r| = delta``; there the inner branch's slope,
    1, is returned.  Not graded: IRLS never needs ``psi'``; the Hessian of
    the cost, ``H^T diag(psi'(r)) H``, does.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    delta : float
        Positive threshold, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        1.0 in the quadratic zone, 0.0 in the linear tails.

    Raises
    ------
    ValueError
        If ``delta`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> huber_dpsi([0.0, 1.0, 2.0], 1.0)
    array([1., 1., 0.])
    """
    d = as_tune(delta, "delta")
    out = np.where(np.abs(as_residuals(r)) <= d, 1.0, 0.0)
    return scalar_or_array(out, r)


# --------------------------------------------------------------------------
# Cauchy (Lorentzian): logarithmic tails.  Non-convex; psi redescends to 0.
# --------------------------------------------------------------------------

def cauchy_rho(r: ArrayLike, c: float) -> Value:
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
        The cost of each residual (dimensionless).

    Raises
    ------
    ValueError
        If ``c`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> cauchy_rho([0.5, 2.0, 10.0], 1.0).round(4)
    array([0.1116, 0.8047, 2.3076])
    """
    c = as_tune(c, "c")
    u = as_residuals(r) / c
    return scalar_or_array(0.5 * c * c * np.log1p(u * u), r)


def cauchy_psi(r: ArrayLike, c: float) -> Value:
    """Cauchy influence ``psi = r / (1 + (r/c)^2)``: peaks at ``|r| = c``, then falls.

    Redescending: beyond ``c`` a residual pulls less the further it lies,
    which is what lets Cauchy ignore a gross outlier (from a good start).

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
    c = as_tune(c, "c")
    x = as_residuals(r)
    u = x / c
    return scalar_or_array(x / (1.0 + u * u), r)


def cauchy_weight(r: ArrayLike, c: float) -> Value:
    """Cauchy IRLS weight ``w = psi / r = 1 / (1 + (r/c)^2)``, with ``w(0) = 1``.

    No special case at ``r = 0``: the denominator is at least 1.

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
    c = as_tune(c, "c")
    u = as_residuals(r) / c
    return scalar_or_array(1.0 / (1.0 + u * u), r)


def cauchy_dpsi(r: ArrayLike, c: float) -> Value:
    """Slope of Cauchy's influence, ``psi' = (1 - (r/c)^2) / (1 + (r/c)^2)^2`` (given).

    Equal to ``w (2 w - 1)`` with ``w`` the Cauchy weight: positive inside
    ``|r| < c``, negative beyond, which is where the cost stops being convex
    (a point past ``c`` pulls less the further it goes).  Not graded.

    Parameters
    ----------
    r : float or array_like of float64, any shape
        Whitened residual(s), dimensionless.
    c : float
        Positive kernel width, same units as ``r``.

    Returns
    -------
    float or ndarray of float64, same shape as ``r``
        1 at ``r = 0``, 0 at ``|r| = c``, tending to 0 from below as ``|r|`` grows.

    Raises
    ------
    ValueError
        If ``c`` is not positive and finite, or ``r`` is not finite.

    Examples
    --------
    >>> cauchy_dpsi([0.0, 1.0, 3.0], 1.0)
    array([ 1.  ,  0.  , -0.08])
    """
    c = as_tune(c, "c")
    u = as_residuals(r) / c
    q = 1.0 / (1.0 + u * u)
    out = q * (2.0 * q - 1.0)
    return scalar_or_array(out, r)


# --------------------------------------------------------------------------
# Plain least squares (so instruments can compare against it), and the
# records that gather each kernel's functions (given, not graded).
# --------------------------------------------------------------------------

def _l2_rho(r: ArrayLike, tune: float | None = None) -> Value:
    x = as_residuals(r)
    return scalar_or_array(0.5 * x * x, r)


def _l2_psi(r: ArrayLike, tune: float | None = None) -> Value:
    return scalar_or_array(as_residuals(r) * 1.0, r)


def _l2_weight(r: ArrayLike, tune: float | None = None) -> Value:
    return scalar_or_array(np.ones_like(as_residuals(r)), r)


def _l2_dpsi(r: ArrayLike, tune: float | None = None) -> Value:
    return scalar_or_array(np.ones_like(as_residuals(r)), r)


@dataclass(frozen=True)
class Kernel:
    """One robust kernel with its functions and properties, as Ceres's ``loss_function.h`` has it.

    Every function takes ``(r, tune)``: ``r`` a whitened residual (float or
    array of any shape, dimensionless) and ``tune`` the kernel's constant in
    the same units (ignored by ``l2``); it returns a float for a scalar
    ``r``, else a float64 array of ``r``'s shape.

    Attributes
    ----------
    name : str
        ``"l2"``, ``"huber"`` or ``"cauchy"``.
    tune : str or None
        Name of the kernel's constant: ``"delta"``, ``"c"``, or None for l2.
    rho : callable
        The cost ``rho(r, tune)``.
    psi : callable
        The influence ``psi = rho'``.
    weight : callable
        The IRLS weight ``psi(r) / r``, with ``weight(0) = 1``.
    dpsi : callable
        The slope of the influence, ``psi' = rho''``.
    convex : bool
        True when ``rho`` is convex in ``r``.
    bounded : bool
        True when ``sup |psi|`` is finite (a point's pull is capped).
    redescending : bool
        True when ``psi -> 0`` as ``|r| -> inf`` (a far point stops pulling).
    about : str
        The formulas and the values at ``r = 0``, as one line.
    """

    name: str
    tune: str | None
    rho: Callable[..., Value]
    psi: Callable[..., Value]
    weight: Callable[..., Value]
    dpsi: Callable[..., Value]
    convex: bool
    bounded: bool
    redescending: bool
    about: str = ""


L2 = Kernel(
    "l2", None, _l2_rho, _l2_psi, _l2_weight, _l2_dpsi, convex=True, bounded=False,
    redescending=False,
    about="rho = r^2/2, psi = r, weight = 1, psi' = 1; at r = 0: rho = 0, psi = 0, "
          "weight = 1, psi' = 1")
HUBER = Kernel(
    "huber", "delta", huber_rho, huber_psi, huber_weight, huber_dpsi, convex=True, bounded=True,
    redescending=False,
    about="rho = r^2/2 for |r| <= delta, else delta (|r| - delta/2); psi = clip(r, -delta, "
          "delta); weight = min(1, delta/|r|); psi' = 1 inside, 0 outside; at r = 0: rho = 0, "
          "psi = 0, weight = 1, psi' = 1")
CAUCHY = Kernel(
    "cauchy", "c", cauchy_rho, cauchy_psi, cauchy_weight, cauchy_dpsi, convex=False,
    bounded=True, redescending=True,
    about="rho = (c^2/2) log(1 + (r/c)^2); psi = r / (1 + (r/c)^2); weight = 1 / (1 + (r/c)^2); "
          "psi' = (1 - (r/c)^2) / (1 + (r/c)^2)^2; at r = 0: rho = 0, psi = 0, weight = 1, "
          "psi' = 1")

KERNELS: dict[str, Kernel] = {k.name: k for k in (L2, HUBER, CAUCHY)}


def get_kernel(kernel: str | Kernel) -> Kernel:
    """The :class:`Kernel` record of a name (``"l2"``, ``"huber"``, ``"cauchy"``) or record (given).

    Every function that takes a ``kernel`` argument goes through it, so a
    name and a record are interchangeable everywhere.

    Parameters
    ----------
    kernel : str or Kernel
        A kernel name, case-insensitive, or a record (returned as it is).

    Returns
    -------
    Kernel
        The record.

    Raises
    ------
    ValueError
        If ``kernel`` is neither a known name nor a record; the message names the choices.

    Examples
    --------
    >>> get_kernel("Cauchy").tune, get_kernel(HUBER) is HUBER
    ('c', True)
    """
    if isinstance(kernel, Kernel):
        return kernel
    if isinstance(kernel, str) and kernel.lower() in KERNELS:
        return KERNELS[kernel.lower()]
    raise ValueError(f"kernel must be one of {sorted(KERNELS)} or a Kernel; got {kernel!r}")
