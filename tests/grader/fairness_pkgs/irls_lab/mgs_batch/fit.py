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
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import as_design, as_finite, as_positive_int, as_theta, as_tune, as_weights
from .kernels import Kernel, get_kernel
from .scale import mad_sigma

__all__ = ["weighted_lstsq", "irls", "IRLSResult", "irls_batch", "IRLSBatch", "robust_cost"]

Array = NDArray[np.float64]


def _rank_deficient(p: int) -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError(
        f"the weighted design is rank deficient (p = {p}): too few rows carry weight, or the "
        "weighted columns are dependent")


def _weighted_solve(H: Array, z: Array, w: Array) -> Array:
    """Minimise ``sum_i w_i (z_i - h_i^T theta)^2`` by QR of the row-scaled design.

    H: (N, p), z: (N,), w: (N,) non-negative, all float64 and already checked.
    Returns theta: (p,).  Raises LinAlgError when the weighted design has
    rank below p.
    """
    return _weighted_solve_batch(H, z[None, :], w[None, :])[0]


def weighted_lstsq(H: ArrayLike, z: ArrayLike, w: ArrayLike) -> Array:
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
    ndarray, shape (p,), float64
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
    H, z = as_design(H, z)
    return _weighted_solve(H, z, as_weights(w, z.size))


KernelArg = str | Kernel | Callable[..., object]


def _weight_function(kernel: KernelArg) -> Callable[..., object]:
    """A kernel name or record, or a callable ``weight(r, tune)``, as a weight function (given)."""
    if callable(kernel) and not isinstance(kernel, Kernel):
        return kernel
    return get_kernel(kernel).weight


def _check_scale(scale: str | float) -> float | None:
    """``"mad"`` (re-estimated every sweep) -> None, or a fixed positive float (given)."""
    if isinstance(scale, str):
        if scale.lower() != "mad":
            raise ValueError(f'scale must be "mad" or a positive number; got {scale!r}')
        return None
    return as_tune(scale, "scale")


def _check_tol(tol: float) -> float:
    """The step tolerance: a positive finite float (given)."""
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be positive and finite; got {tol!r}")
    return tol


def _residuals(H: Array, Z: Array, Theta: Array) -> Array:
    """Residuals ``Z - Theta H^T`` of B fits at once, (B, N) (given).

    Accumulated column by column with elementwise operations, so that one fit
    (B = 1) rounds exactly as each row of a batch does; a matrix product
    would let BLAS pick a different summation for each shape.
    """
    acc = Theta[:, :1] * H[:, 0]
    for j in range(1, H.shape[1]):
        acc = acc + Theta[:, j:j + 1] * H[:, j]
    return Z - acc


_MAD_ZERO = ("the MAD scale of the residuals is zero (at least half of them are exactly zero), "
             "so whitened residuals are undefined: pass a fixed scale")


@dataclass(frozen=True)
class IRLSResult:
    """What :func:`irls` returns (given).

    Attributes
    ----------
    theta : ndarray, shape (p,), float64
        The final estimate, in model units.
    w : ndarray, shape (N,), float64
        Weights at the final estimate, in [0, 1] for Huber and Cauchy: the
        fit's verdict on each measurement.
    scale : float
        The scale ``s`` that whitened the final residuals (their MAD, or the
        fixed value given), in measurement units.
    sweeps : int
        Weighted solves performed, ``1 <= sweeps <= iters``.
    converged : bool
        True when the last step was below ``tol``.
    theta_trace : ndarray, shape (sweeps, p), float64
        The estimate after each sweep (the last row is ``theta``).
    sum_w_trace : ndarray, shape (sweeps,), float64
        The sum of the weights that produced each row of ``theta_trace``
        (the start's residuals give the first row's weights).
    """

    theta: Array
    w: Array
    scale: float
    sweeps: int
    converged: bool
    theta_trace: Array
    sum_w_trace: Array


def irls(H: ArrayLike, z: ArrayLike, kernel: KernelArg, tune: float,
         theta0: ArrayLike | None = None, scale: str | float = "mad", iters: int = 50,
         tol: float = 1e-10) -> IRLSResult:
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
    kernel : {"l2", "huber", "cauchy"}, Kernel or callable
        The robust kernel, by name or record (its ``weight`` is used), or any
        weight function ``w(r, tune)`` that maps whitened residuals to weights.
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
    IRLSResult
        ``theta`` (p,), ``w`` (N,), ``scale``, ``sweeps``, ``converged``,
        ``theta_trace`` (sweeps, p) and ``sum_w_trace`` (sweeps,): see
        :class:`IRLSResult`.  Plain arrays, floats, ints and bools in a
        frozen record, so the grader's channel can send it as a dict of its
        fields; returning a mapping with exactly these keys is accepted too.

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
    >>> fit = irls(H, [1, 3, 5, 0], "cauchy", 1.0, theta0=[1.0, 2.0], scale=1.0)
    >>> fit.theta_trace[0].round(4), fit.theta.round(3), fit.converged
    (array([1.0892, 1.8662]), array([1.1  , 1.848]), True)
    """
    H, z = as_design(H, z)
    out = irls_batch(H, z[None, :], kernel, tune,
                     None if theta0 is None else as_theta(theta0, H.shape[1], "theta0"),
                     scale, iters, tol, _trace=True)
    return out


@dataclass(frozen=True)
class IRLSBatch:
    """What :func:`irls_batch` returns: row ``b`` is the fit of data set ``Z[b]`` (given).

    Attributes
    ----------
    theta : ndarray, shape (B, p), float64
        The final estimates, model units.
    w : ndarray, shape (B, N), float64
        Weights at each final estimate.
    scale : ndarray, shape (B,), float64
        The scale that whitened each fit's final residuals, measurement units.
    sweeps : ndarray, shape (B,), int64
        Weighted solves performed for each fit, between 1 and ``iters``.
    converged : ndarray, shape (B,), bool
        True where the fit's last step was below ``tol``.
    """

    theta: Array
    w: Array
    scale: Array
    sweeps: NDArray[np.int64]
    converged: NDArray[np.bool_]


def _weighted_solve_batch(H: Array, Z: Array, W: Array) -> Array:
    """``_weighted_solve`` for B weight vectors and data sets at once (optional, with irls_batch).

    H: (N, p); Z, W: (B, N), W >= 0.  Returns theta: (B, p).  The weighted
    columns ``W^1/2 h_j`` and ``W^1/2 z`` of all B systems are orthogonalised
    together by modified Gram-Schmidt -- a loop over the p columns, each
    step one array operation over the B fits -- which gives the triangular
    factor ``R`` (B, p, p) and ``c = Q^T W^1/2 z`` (B, p); then p
    back-substitution steps.  Gram-Schmidt run on the right-hand side as on
    a column is backward stable for least squares (Bjorck), like Householder
    QR: the conditioning is that of ``W^1/2 H``.  Every reduction runs along
    the last axis of a (B, N) array, so one fit (B = 1) rounds exactly as
    each row of a batch does.  Raises LinAlgError when some fit's weighted
    design is rank deficient.
    """
    B = Z.shape[0]
    N, p = H.shape
    root = np.sqrt(W)
    V = root[:, None, :] * H.T[None, :, :]         # (B, p, N): the weighted columns
    y = root * Z                                    # (B, N)
    R = np.zeros((B, p, p))
    c = np.zeros((B, p))
    norms0 = np.sqrt(np.einsum("bjn,bjn->bj", V, V))
    for j in range(p):
        nj = np.sqrt(np.einsum("bn,bn->b", V[:, j], V[:, j]))
        if N < p or np.any(nj <= 1e3 * N * np.finfo(float).eps * np.maximum(norms0[:, j], 1e-300)) \
                or np.any(nj == 0):
            raise _rank_deficient(p)
        q = V[:, j] / nj[:, None]
        R[:, j, j] = nj
        for k in range(j + 1, p):
            R[:, j, k] = np.einsum("bn,bn->b", q, V[:, k])
            V[:, k] = V[:, k] - R[:, j, k][:, None] * q
        c[:, j] = np.einsum("bn,bn->b", q, y)
        y = y - c[:, j][:, None] * q
    theta = np.zeros((B, p))
    for j in range(p - 1, -1, -1):
        done = np.einsum("bk,bk->b", R[:, j, j + 1:], theta[:, j + 1:])
        theta[:, j] = (c[:, j] - done) / R[:, j, j]
    return theta


def irls_batch(H: ArrayLike, Z: ArrayLike, kernel: KernelArg, tune: float,
               theta0: ArrayLike | None = None, scale: str | float = "mad", iters: int = 50,
               tol: float = 1e-10, **kwargs) -> IRLSBatch:
    """:func:`irls` for B data sets that share one design, vectorised over the batch.

    Row ``b`` of the result is ``irls(H, Z[b], kernel, tune, theta0[b], scale,
    iters, tol)`` (to rounding: 1e-12 in ``theta`` and ``w``, the same sweep
    count).  Every sweep works on the fits still running, all at once: their
    residuals, scales, weights and one batched QR solve
    (:func:`_weighted_solve_batch`).  A fit whose step falls below ``tol``
    is frozen while the others go on; the loop over sweeps is the only
    Python loop.  On the drills' 20,000 clean bench draws that is dozens of
    times faster than a loop of :func:`irls` calls (``bench/labs_bench.py``
    measures the ratio).

    Not graded: the hidden suite never calls it, so writing it is an
    optional exercise in vectorising the loop you wrote for :func:`irls`.

    Parameters
    ----------
    H : array_like, shape (N, p), float64
        The design every data set shares.
    Z : array_like, shape (B, N), float64
        B data sets, one per row, measurement units.
    kernel : {"l2", "huber", "cauchy"}, Kernel or callable
        As for :func:`irls`; a callable weight function is called on (B', N) arrays.
    tune : float
        Huber ``delta`` or Cauchy ``c``, whitened units, positive.
    theta0 : array_like, shape (p,) or (B, p), float64, optional
        One start for every fit, or one per fit.  Default: each data set's
        ordinary least-squares fit.
    scale : "mad" or float, optional
        ``"mad"`` re-estimates each fit's scale every sweep; a positive float
        fixes it for all (measurement units).
    iters : int, optional
        Maximum sweeps per fit (default 50).
    tol : float, optional
        Step tolerance per fit, model units (default 1e-10).

    Returns
    -------
    IRLSBatch
        ``theta`` (B, p), ``w`` (B, N), ``scale`` (B,), ``sweeps`` (B,) int64
        and ``converged`` (B,) bool: see :class:`IRLSBatch`.

    Raises
    ------
    ValueError
        If shapes disagree, an argument is invalid, or some fit's MAD scale is zero.
    numpy.linalg.LinAlgError
        If some fit's weighted design is rank deficient.

    Examples
    --------
    Chapter 3's four points and the same points with the bad one repaired,
    Cauchy with c = 1 on raw residuals from the consensus line:

    >>> H = [[1, 0], [1, 1], [1, 2], [1, 3]]
    >>> out = irls_batch(H, [[1, 3, 5, 0], [1, 3, 5, 7]], "cauchy", 1.0,
    ...                  theta0=[1.0, 2.0], scale=1.0)
    >>> out.theta.round(3), out.sweeps
    (array([[1.1  , 1.848],
           [1.   , 2.   ]]), array([13,  1]))
    """
    trace_one = kwargs.pop("_trace", False)
    if kwargs:
        raise TypeError(f"unexpected arguments {sorted(kwargs)}")
    H = as_finite(H, "H", (None, None))
    Z = as_finite(Z, "Z", (None, H.shape[0]))
    if H.shape[0] < H.shape[1]:
        raise ValueError("fewer rows than parameters")
    wf = _weight_function(kernel)
    tune = as_tune(tune, "tune")
    fixed = _check_scale(scale)
    iters = as_positive_int(iters, "iters")
    tol = _check_tol(tol)
    B, N = Z.shape
    p = H.shape[1]
    if theta0 is None:
        T = _weighted_solve_batch(H, Z, np.ones((B, N)))
    else:
        T0 = np.asarray(theta0, dtype=float)
        if T0.shape not in ((p,), (B, p)):
            raise ValueError("theta0 must be (p,) or (B, p)")
        T = as_finite(np.broadcast_to(T0, (B, p)), "theta0").copy()

    def weights(T, rows):
        Rz = _residuals(H, Z[rows], T[rows])
        if fixed is None:
            s = np.array([mad_sigma(r) for r in Rz])
            if np.any(s == 0):
                raise ValueError(_MAD_ZERO)
        else:
            s = np.full(len(Rz), fixed)
        return np.asarray(wf(Rz / s[:, None], tune), dtype=float).reshape(Rz.shape), s

    sweeps = np.zeros(B, dtype=np.int64)
    conv = np.zeros(B, dtype=bool)
    trace, sums = [], []
    for _ in range(iters):
        run = np.flatnonzero(~conv)
        if run.size == 0:
            break
        W, _ = weights(T, run)
        new = _weighted_solve_batch(H, Z[run], W)
        step = np.max(np.abs(new - T[run]), axis=1)
        T[run] = new
        sweeps[run] += 1
        conv[run] = step < tol
        if trace_one:
            trace.append(new[0].copy())
            sums.append(float(W[0].sum()))
    W, s = weights(T, np.arange(B))
    if trace_one:
        return IRLSResult(T[0], W[0], float(s[0]), int(sweeps[0]), bool(conv[0]),
                          np.array(trace), np.array(sums))
    return IRLSBatch(T, W, s.astype(float), sweeps, conv)


def robust_cost(H: ArrayLike, z: ArrayLike, theta: ArrayLike, kernel: str | Kernel,
                tune: float = 1.0, scale: float = 1.0) -> float:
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
    kernel : {"l2", "huber", "cauchy"} or Kernel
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
    H, z = as_design(H, z)
    k = get_kernel(kernel)
    t, s = as_tune(tune, "tune"), as_tune(scale, "scale")
    theta = as_theta(theta, H.shape[1])
    r = _residuals(H, z[None, :], theta[None, :])[0] / s
    return float(np.sum(k.rho(r, t)))
