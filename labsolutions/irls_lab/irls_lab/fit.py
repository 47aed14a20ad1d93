"""Weighted least squares and the IRLS loop built on it.

IRLS is the observation that the stationarity condition of a robust cost,
``sum_i psi(r_i) h_i = 0``, is the weighted normal equations
``H^T W H theta = H^T W z`` with ``w_i = psi(r_i) / r_i``.  So each sweep
freezes the weights at the current residuals and runs an ordinary weighted
solve.  The solve scales the rows of H by ``sqrt(w)`` (W is never formed) and
goes through a QR factorisation, never an inverse.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from scipy.linalg import solve_triangular

from ._checks import as_design, as_theta, as_tune, as_weights
from .kernels import kernel_functions
from .scale import mad_sigma

__all__ = ["weighted_lstsq", "irls", "robust_cost"]


def _weighted_solve(H, z, w):
    """Minimise ``sum_i w_i (z_i - h_i^T theta)^2`` by QR of the row-scaled design.

    H: (N, p), z: (N,), w: (N,) non-negative, all float64 and already checked.
    Returns theta: (p,).  Raises LinAlgError when the weighted design has
    rank below p.
    """
    ### BEGIN SOLUTION
    s = np.sqrt(w)
    A = H * s[:, None]                      # W^1/2 H by broadcasting, O(N p)
    Q, Rq = np.linalg.qr(A, mode="reduced")
    d = np.abs(np.diag(Rq))
    if d.size == 0 or d.max() == 0.0 or d.min() <= np.finfo(float).eps * max(A.shape) * d.max():
        raise np.linalg.LinAlgError(
            f"the weighted design is rank deficient (p = {H.shape[1]}): too few rows "
            "carry weight, or the weighted columns are dependent")
    return solve_triangular(Rq, Q.T @ (z * s), lower=False)
    ### END SOLUTION


def weighted_lstsq(H, z, w):
    """Weighted least-squares estimate ``argmin sum_i w_i (z_i - h_i^T theta)^2``.

    The rows of ``H`` and ``z`` are multiplied by ``sqrt(w_i)`` (so the dense
    ``W = diag(w)`` is never built) and the scaled system is solved by a
    reduced QR factorisation and one triangular solve: the conditioning is
    that of ``W^1/2 H``, not of ``H^T W H``.

    Parameters
    ----------
    H : array_like, shape (N, p), float64
        Design matrix; row i is ``h_i^T`` (for a line, ``(1, x_i)``).
    z : array_like, shape (N,), float64
        Measurements, in measurement units.
    w : array_like, shape (N,), float64
        Non-negative weights (dimensionless).  A zero weight removes a row.

    Returns
    -------
    theta : ndarray, shape (p,), float64
        The estimate, in model units.

    Raises
    ------
    ValueError
        If the shapes disagree, or a weight is negative or not finite.
    numpy.linalg.LinAlgError
        If fewer than p independent rows carry weight.

    Examples
    --------
    Chapter 2's three points with the last one turned down to 0.01:

    >>> H = [[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]]
    >>> weighted_lstsq(H, [1.0, 3.0, 4.0], [1.0, 1.0, 0.01]).round(4)
    array([1.0095, 1.9714])
    """
    ### BEGIN SOLUTION
    H, z = as_design(H, z)
    w = as_weights(w, H.shape[0])
    return _weighted_solve(H, z, w)
    ### END SOLUTION


def _weight_function(kernel):
    """A kernel name, or a callable ``weight(r, tune)``, as a weight function (given)."""
    if callable(kernel):
        return kernel
    return kernel_functions(kernel)[2]


def _check_loop(iters, tol):
    """Validate the sweep cap and the step tolerance (given)."""
    if isinstance(iters, bool) or not isinstance(iters, numbers.Integral) or iters < 1:
        raise ValueError(f"iters must be a positive integer; got {iters!r}")
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be positive and finite; got {tol!r}")
    return int(iters), tol


def _check_scale(scale):
    """``"mad"`` (re-estimated every sweep) or a fixed positive float (given)."""
    if isinstance(scale, str):
        if scale.lower() != "mad":
            raise ValueError(f'scale must be "mad" or a positive number; got {scale!r}')
        return None
    return as_tune(scale, "scale")


def _current_scale(r, fixed):
    """The scale that whitens this sweep's residuals (given)."""
    if fixed is not None:
        return fixed
    s = mad_sigma(r)
    if s == 0.0:
        raise ValueError(
            "the MAD scale of the residuals is zero (at least half of them are "
            "exactly zero), so whitened residuals are undefined: pass a fixed scale")
    return s


def irls(H, z, kernel, tune, theta0=None, scale="mad", iters=50, tol=1e-10):
    """Iteratively reweighted least squares for a robust cost ``sum_i rho(r_i / s)``.

    Each sweep: residuals ``r = z - H theta`` at the current estimate; scale
    ``s`` (the MAD of these residuals, or the fixed value given); weights
    ``w_i = weight(r_i / s, tune)``; then a weighted least-squares solve
    (:func:`weighted_lstsq`).  The loop stops when no parameter moves by
    ``tol`` or more, or after ``iters`` sweeps.

    A robust cost polishes a start; it does not search.  From a least-squares
    start on a masked problem (the outlier already owns the fit) Huber
    converges to a wrong line and Cauchy can settle in a wrong basin: give a
    consensus start (:func:`lmeds_line`) when contamination is heavy.

    Parameters
    ----------
    H : array_like, shape (N, p), float64
        Design matrix.
    z : array_like, shape (N,), float64
        Measurements, in measurement units.
    kernel : {"huber", "cauchy"} or callable
        The robust kernel, by name, or any weight function ``w(r, tune)``
        that maps whitened residuals to weights.
    tune : float
        Huber ``delta`` or Cauchy ``c``, in whitened units (sigmas), positive.
        1.345 and 2.3849 give 95 % efficiency on Gaussian data.
    theta0 : array_like, shape (p,), float64, optional
        Starting estimate.  Default: the ordinary least-squares fit.
    scale : "mad" or float, optional
        ``"mad"`` (default) re-estimates ``s = mad_sigma(r)`` every sweep; a
        positive float fixes ``s`` (measurement units).  ``scale=1.0`` applies
        ``tune`` to the raw residuals, as the lesson's worked examples do.
    iters : int, optional
        Maximum number of sweeps (weighted solves), default 50.
    tol : float, optional
        Convergence threshold on ``max |theta_new - theta_old|``, in model
        units, default 1e-10.

    Returns
    -------
    theta : ndarray, shape (p,), float64
        The final estimate.
    w : ndarray, shape (N,), float64
        Weights at the final estimate: the fit's verdict on each measurement.
    sweeps : int
        Number of weighted solves performed (1 <= sweeps <= iters).
    trace : dict
        ``"theta"``: ndarray (sweeps, p), the estimate after each sweep;
        ``"sum_w"``: ndarray (sweeps,), the sum of the weights that produced
        it (the start's residuals give the first row's weights);
        ``"converged"``: bool, True when the last step was below ``tol``.
        Only plain arrays, floats, ints and bools: safe to send across a
        process boundary.

    Raises
    ------
    ValueError
        If shapes disagree, ``tune``/``scale``/``iters``/``tol`` are invalid,
        the kernel name is unknown, or the MAD scale collapses to zero.
    numpy.linalg.LinAlgError
        If a sweep's weighted design is rank deficient.

    Examples
    --------
    Chapter 3's four points, Cauchy with c = 1 on the raw residuals, from
    the consensus line (1, 2):

    >>> H = [[1, 0], [1, 1], [1, 2], [1, 3]]
    >>> theta, w, sweeps, trace = irls(H, [1, 3, 5, 0], "cauchy", 1.0,
    ...                                theta0=[1.0, 2.0], scale=1.0)
    >>> trace["theta"][0].round(4), theta.round(3), trace["converged"]
    (array([1.0892, 1.8662]), array([1.1  , 1.848]), True)
    """
    ### BEGIN SOLUTION
    H, z = as_design(H, z)
    N, p = H.shape
    weight = _weight_function(kernel)
    tune = as_tune(tune, "tune")
    fixed = _check_scale(scale)
    iters, tol = _check_loop(iters, tol)
    if theta0 is None:
        theta = _weighted_solve(H, z, np.ones(N))
    else:
        theta = as_theta(theta0, p, "theta0")

    def weights_at(theta):
        r = z - H @ theta
        w = np.asarray(weight(r / _current_scale(r, fixed), tune), dtype=float)
        if w.shape != (N,):
            raise ValueError(f"the weight function returned shape {w.shape}; expected ({N},)")
        return w

    thetas, sums, converged = [], [], False
    for _ in range(iters):
        w = weights_at(theta)
        new = _weighted_solve(H, z, as_weights(w, N))
        step = float(np.max(np.abs(new - theta)))
        thetas.append(new)
        sums.append(float(w.sum()))
        theta = new
        if step < tol:
            converged = True
            break
    trace = {"theta": np.array(thetas), "sum_w": np.array(sums), "converged": converged}
    return theta, weights_at(theta), len(thetas), trace
    ### END SOLUTION


def robust_cost(H, z, theta, kernel, tune=1.0, scale=1.0):
    """Total robust cost ``J(theta) = sum_i rho(r_i / s; tune)``, ``r = z - H theta``.

    The number to compare between two solves of one problem: two starts that
    converge to different ``J`` have found different basins.

    Parameters
    ----------
    H : array_like, shape (N, p), float64
        Design matrix.
    z : array_like, shape (N,), float64
        Measurements.
    theta : array_like, shape (p,), float64
        The estimate at which to evaluate the cost.
    kernel : {"l2", "huber", "cauchy"}
        Which cost (``"l2"`` is ``r^2 / 2`` and ignores ``tune``).
    tune : float, optional
        Huber ``delta`` or Cauchy ``c`` in whitened units (default 1.0).
    scale : float, optional
        Fixed scale ``s`` that whitens the residuals (default 1.0: raw).

    Returns
    -------
    float
        The cost (dimensionless).

    Raises
    ------
    ValueError
        If shapes disagree, the kernel is unknown, or ``tune``/``scale`` are
        not positive.

    Examples
    --------
    >>> H = [[1, 0], [1, 1], [1, 2], [1, 3]]
    >>> robust_cost(H, [1, 3, 5, 0], [1.0, 2.0], "huber", 1.0)
    6.5
    """
    ### BEGIN SOLUTION
    H, z = as_design(H, z)
    theta = as_theta(theta, H.shape[1])
    rho = kernel_functions(kernel)[0]
    s = as_tune(scale, "scale")
    tune = as_tune(tune, "tune")
    return float(np.sum(rho((z - H @ theta) / s, tune)))
    ### END SOLUTION
