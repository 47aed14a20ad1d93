"""Lab 3 -- robust costs and IRLS: what one wrong measurement does, and how to find out.

==========================================  =================================================
``huber_rho/psi/weight(r, delta)``           Huber's cost, influence and IRLS weight
``cauchy_rho/psi/weight(r, c)``              Cauchy's cost, influence and IRLS weight
``mad_sigma(r)``                             robust scale, 1.4826 x median absolute deviation
``weighted_lstsq(H, z, w)``                  one weighted solve: row scaling + QR, no W, no inverse
``irls(H, z, kernel, tune, ...)``            the reweighting loop, with a per-sweep trace
``robust_cost(H, z, theta, kernel, tune)``   total cost J(theta), to compare two solves
``two_point_line(x, z, i, j)``               the exact line through two points
``lmeds_line(x, z)``                         least-median-of-squares start over all pairs
``shares(H, z, theta, kernel, tune)``        each point's share of every gradient arm
``frozen_offset(H, z, k, delta)``            where Huber freezes once the outlier is past delta
``basin_gap(H, z, c, theta_a, theta_b)``     two Cauchy solves, two costs: one basin or two?
``basin_boundary(H, z, theta_a, theta_b,     the c below which a second basin appears
lo, hi)``
``weight_health(w, expected_outlier_rate)``  mean weight, effective sample size, verdict
``weight_monitor(mean_weights, window)``     windowed alarm on the mean weight
==========================================  =================================================

Given (not graded): ``line_design(x)``, the lesson's data sets
``bench_points(clean=False)`` and ``four_points()``, and input checks.

Residuals passed to a kernel are whitened: ``delta`` and ``c`` are counts of
standard deviations.  Every function returns plain data (floats, ints,
bools, NumPy arrays, and dicts or tuples of them).
"""

from __future__ import annotations

from .consensus import line_design, lmeds_line, two_point_line
from .data import BENCH_OUTLIER, BENCH_PULL, bench_points, four_points
from .fit import irls, robust_cost, weighted_lstsq
from .instruments import (basin_boundary, basin_gap, frozen_offset, shares, weight_health,
                          weight_monitor)
from .kernels import (cauchy_psi, cauchy_rho, cauchy_weight, huber_psi, huber_rho,
                      huber_weight)
from .scale import MAD_TO_SIGMA, mad_sigma

__all__ = [
    "huber_rho", "huber_psi", "huber_weight",
    "cauchy_rho", "cauchy_psi", "cauchy_weight",
    "mad_sigma", "MAD_TO_SIGMA",
    "weighted_lstsq", "irls", "robust_cost",
    "line_design", "two_point_line", "lmeds_line",
    "shares", "frozen_offset", "basin_gap", "basin_boundary",
    "weight_health", "weight_monitor",
    "bench_points", "four_points", "BENCH_OUTLIER", "BENCH_PULL",
]
