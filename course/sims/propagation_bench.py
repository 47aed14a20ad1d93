"""The Propagation Bench: when does J Sigma J^T stop being true?

A LiDAR return at range ``r_range`` (m) and a fixed bearing, with Gaussian
range and bearing errors.  The bench compares two answers to "where is the
point, and how uncertain?":

* the linearised one -- the mean mapped through ``polar_to_xy`` and the
  covariance through ``J Sigma J^T``, drawn as the 95 % ellipse;
* the true one -- ``n`` seeded samples pushed through the exact map (the
  cloud), with its sample mean and covariance, and the closed-form exact mean
  ``r cos(theta) exp(-sigma_theta^2 / 2)``.

Inputs are plain floats (the bearing sigma in degrees, because that is how a
user types it; it is converted once, here); the output is a dict of floats
and lists, so a browser front end can drive the same model.
:func:`readouts` is what the browser bench shows: :func:`run` with the cloud
drawn from the portable generator (:mod:`course.sims.prng`) that the page
implements too; the chapter's figures keep NumPy's generator.
"""

from __future__ import annotations

import math

import numpy as np

from course.numerics import propagation as pr
from course.sims.prng import Xoshiro128
from course.sims.registry import merge_params

BEARING_DEG = 30.0        # the lesson's worked example
P_ELLIPSE = 0.95

# The browser bench's parameters and their defaults (the lesson's settings).
PARAMS = {"r_range": 10.0, "sigma_range": 0.10, "sigma_bearing_deg": 2.0, "seed": 0}


def run(r_range: float = 10.0, sigma_range: float = 0.10, sigma_bearing_deg: float = 2.0,
        bearing_deg: float = BEARING_DEG, n: int = 900, seed: int = 0,
        ellipse_points: int = 120, rng=None) -> dict:
    """One setting of the bench.

    Parameters
    ----------
    r_range : float
        Range, metres (> 0).
    sigma_range : float
        Range standard deviation, metres (> 0).
    sigma_bearing_deg : float
        Bearing standard deviation, **degrees** (> 0).
    bearing_deg : float
        Bearing of the return, degrees.
    n : int
        Samples in the cloud (the widget shows 900).
    seed : int
        Seed of the cloud.
    rng : optional
        Draw source for the cloud (``standard_normal(size)``: ``n`` range
        errors, then ``n`` bearing errors); by default
        :func:`course.numerics.propagation.push_through` with ``seed``.

    Returns
    -------
    dict
        ``mean_linear`` (2,), ``cov_linear`` (2, 2), ``ellipse`` {axes, angle_deg, x, y},
        ``cloud`` (n, 2), ``mean_mc`` (2,), ``cov_mc`` (2, 2), ``mean_exact`` (2,),
        ``shift_mc`` and ``shift_exact`` (m, distance from the linearised mean),
        ``trace_ratio_mc`` and ``trace_ratio_exact`` (true / linear),
        ``inside_95`` (fraction of the cloud inside the linearised 95 % ellipse),
        ``cross_range_sigma`` (m) and ``shift_over_cross`` (exact shift / r sigma).
    """
    if r_range <= 0 or sigma_range <= 0 or sigma_bearing_deg <= 0:
        raise ValueError("range and both standard deviations must be positive")
    if int(n) != n or n < 2:
        raise ValueError(f"n must be an integer >= 2; got {n!r}")
    b = math.radians(bearing_deg)
    sb = math.radians(sigma_bearing_deg)
    mean_lin = pr.polar_to_xy(r_range, b)
    cov_lin = pr.propagate(pr.polar_covariance(sigma_range, sb), pr.jacobian_polar(r_range, b))
    k = pr.chi2_radius(P_ELLIPSE, 2)
    axes, angle = pr.ellipse_axes(cov_lin, k)
    t = np.linspace(0.0, 2 * math.pi, ellipse_points)
    ca, sa = math.cos(angle), math.sin(angle)
    ex = mean_lin[0] + axes[0] * np.cos(t) * ca - axes[1] * np.sin(t) * sa
    ey = mean_lin[1] + axes[0] * np.cos(t) * sa + axes[1] * np.sin(t) * ca
    if rng is None:
        cloud = pr.push_through(r_range, b, sigma_range, sb, int(n), seed)
    else:                                   # the same draws, in push_through's order
        r_draw = r_range + sigma_range * rng.standard_normal(int(n))
        cloud = pr.polar_to_xy(r_draw, b + sb * rng.standard_normal(int(n)))
    mean_mc, cov_mc = pr.sample_moments(cloud)
    mean_ex = pr.exact_mean_polar(r_range, b, sb)
    cov_ex = pr.exact_cov_polar(r_range, b, sigma_range, sb)
    from nis_lab import nis
    d2 = nis(cloud - mean_lin, cov_lin)
    tr_lin = float(np.trace(cov_lin))
    shift_ex = float(np.hypot(*(mean_ex - mean_lin)))
    return {
        "r_range": float(r_range), "sigma_range": float(sigma_range),
        "sigma_bearing_deg": float(sigma_bearing_deg), "bearing_deg": float(bearing_deg),
        "n": int(n), "seed": int(seed),
        "mean_linear": mean_lin.tolist(), "cov_linear": cov_lin.tolist(),
        "ellipse": {"p": P_ELLIPSE, "k": k, "axes": axes.tolist(),
                    "angle_deg": math.degrees(angle), "x": ex.tolist(), "y": ey.tolist()},
        "cloud": cloud.tolist(),
        "mean_mc": mean_mc.tolist(), "cov_mc": cov_mc.tolist(),
        "mean_exact": mean_ex.tolist(), "cov_exact": cov_ex.tolist(),
        "shift_mc": float(np.hypot(*(mean_mc - mean_lin))),
        "shift_exact": shift_ex,
        "trace_ratio_mc": float(np.trace(cov_mc)) / tr_lin,
        "trace_ratio_exact": float(np.trace(cov_ex)) / tr_lin,
        "inside_95": float(np.mean(d2 <= k * k)),
        "cross_range_sigma": float(r_range * sb),
        "shift_over_cross": shift_ex / float(r_range * sb),
    }


def sweep(sigmas_deg, **kw) -> list:
    """:func:`run` at several bearing sigmas (same seed), without the clouds."""
    out = []
    for s in sigmas_deg:
        res = run(sigma_bearing_deg=s, **kw)
        res.pop("cloud")
        out.append(res)
    return out


def readouts(params: dict | None = None) -> dict:
    """What the browser bench shows, its cloud drawn from the portable generator.

    Parameters
    ----------
    params : dict, optional
        Any of ``PARAMS`` (``r_range`` m, ``sigma_range`` m,
        ``sigma_bearing_deg`` degrees, ``seed`` of the 900-sample cloud); the
        rest take their defaults.  The bearing is the lesson's 30 degrees.

    Returns
    -------
    dict
        ``shift_mc`` and ``shift_exact`` (m), ``trace_ratio_mc`` and
        ``trace_ratio_exact``, ``inside_95`` (fraction of the cloud),
        ``axis_major`` and ``axis_minor`` (m, semi-axes of the 95 % ellipse),
        ``cross_range_sigma`` (m) and ``shift_over_cross``.

    Examples
    --------
    >>> r = readouts({"sigma_bearing_deg": 2.0})
    >>> r["axis_major"] > r["axis_minor"] > 0
    True
    """
    p = merge_params(PARAMS, params)
    res = run(p["r_range"], p["sigma_range"], p["sigma_bearing_deg"], seed=p["seed"],
              rng=Xoshiro128(p["seed"]))
    major, minor = res["ellipse"]["axes"]
    keys = ("shift_mc", "shift_exact", "trace_ratio_mc", "trace_ratio_exact", "inside_95")
    out = {k: res[k] for k in keys}
    out.update(axis_major=major, axis_minor=minor, cross_range_sigma=res["cross_range_sigma"],
               shift_over_cross=res["shift_over_cross"])
    return out
