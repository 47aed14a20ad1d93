"""Lab 3 -- robust costs and IRLS: what one wrong measurement does, and how to find out.

==========================================  =================================================
``huber_rho/psi/weight(r, delta)``           Huber's cost, influence and IRLS weight
``cauchy_rho/psi/weight(r, c)``              Cauchy's cost, influence and IRLS weight
``mad_sigma(r)``                             robust scale, MAD_TO_SIGMA x median abs. deviation
``weighted_lstsq(H, z, w)``                  one weighted solve: row scaling + QR, no W, no inverse
``irls(H, z, kernel, tune, ...)``            the reweighting loop: an ``IRLSResult`` with the trace
``robust_cost(H, z, theta, kernel, tune)``   total cost J(theta), to compare two solves
``two_point_line(x, z, i, j)``               the exact line through two points
``lmeds_line(x, z)``                         least-median-of-squares start over all pairs
``shares(H, z, theta, kernel, tune)``        each point's share of every gradient arm
``frozen_offset(H, z, k, delta)``            where Huber freezes once the outlier is past delta
``basin_gap(H, z, c, theta_a, theta_b)``     two Cauchy solves, two costs: one basin or two?
``basin_boundary(H, z, theta_a, theta_b,     the c below which two starts find two basins
lo, hi)``
``basin_fold(H, z, theta0, c0)``             the c at which a basin's minimum meets a saddle
``weight_health(w, expected_outlier_rate)``  mean weight, effective sample size, verdict
``weight_monitor(mean_weights, window)``     windowed alarm on the mean weight
==========================================  =================================================

Given (not graded): the kernel records ``L2``, ``HUBER``, ``CAUCHY`` (with
``huber_dpsi`` and ``cauchy_dpsi``), ``KERNELS`` and ``get_kernel``;
``line_design(x)``; the lesson's data sets ``bench_points(clean=False)`` and
``four_points()``; the result records; and input checks.  Optional, not
graded: ``irls_batch(H, Z, kernel, tune, ...)``, IRLS for many data sets
that share one design, vectorised over the batch.

Residuals passed to a kernel are whitened: ``delta`` and ``c`` are counts of
standard deviations.  Every function returns plain data: floats, ints, bools,
NumPy arrays, tuples of two of them, and frozen records (``IRLSResult``,
``IRLSBatch``, ``BasinGap``, ``WeightHealth``, ``WeightMonitor``) whose
fields are such data.
"""

from __future__ import annotations

from .consensus import line_design, lmeds_line, two_point_line
from .data import BENCH_OUTLIER, BENCH_PULL, bench_points, four_points
from .fit import IRLSBatch, IRLSResult, irls, irls_batch, robust_cost, weighted_lstsq
from .instruments import (
    BasinGap,
    WeightHealth,
    WeightMonitor,
    basin_boundary,
    basin_fold,
    basin_gap,
    frozen_offset,
    shares,
    weight_health,
    weight_monitor,
)
from .kernels import (
    CAUCHY,
    HUBER,
    KERNELS,
    L2,
    Kernel,
    cauchy_dpsi,
    cauchy_psi,
    cauchy_rho,
    cauchy_weight,
    get_kernel,
    huber_dpsi,
    huber_psi,
    huber_rho,
    huber_weight,
)
from .scale import MAD_TO_SIGMA, mad_sigma

__all__ = [
    "huber_rho", "huber_psi", "huber_weight", "huber_dpsi",
    "cauchy_rho", "cauchy_psi", "cauchy_weight", "cauchy_dpsi",
    "Kernel", "L2", "HUBER", "CAUCHY", "KERNELS", "get_kernel",
    "mad_sigma", "MAD_TO_SIGMA",
    "weighted_lstsq", "irls", "IRLSResult", "irls_batch", "IRLSBatch", "robust_cost",
    "line_design", "two_point_line", "lmeds_line",
    "shares", "frozen_offset", "basin_gap", "BasinGap", "basin_boundary", "basin_fold",
    "weight_health", "WeightHealth", "weight_monitor", "WeightMonitor",
    "bench_points", "four_points", "BENCH_OUTLIER", "BENCH_PULL",
]
