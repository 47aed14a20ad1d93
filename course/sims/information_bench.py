"""The Information Stacking Bench: three range readings and a prior.

Two laser rangefinders and an ultrasonic sensor measure one distance; a
prior from the previous step says where it was.  Each source contributes
``1 / sigma^2`` of information; the bench reports the estimate, its
standard deviation and each source's share of the information, for one of
three estimators:

``"OLS"``  every reading counts the same (the sigmas are ignored; the shares
           are equal and no sigma is reported, because OLS assumes one
           unknown common sigma);
``"WLS"``  readings weighted by ``1 / sigma^2``;
``"MAP"``  WLS plus the prior as one more information term.

The estimation itself is :func:`wls_lab.wls`; this module only arranges the
inputs and reads off the outputs.  Plain floats in, a plain dict out;
:func:`readouts` flattens that dict into what the browser bench shows.
"""

from __future__ import annotations

import math

import numpy as np

from course.sims.registry import merge_params
from wls_lab import wls

READINGS = (10.20, 9.80, 12.00)          # laser A, laser B, ultrasonic (m)
LASER_SIGMA = 0.10                       # m
NAMES = ("laser A", "laser B", "ultrasonic", "prior")
ESTIMATORS = ("OLS", "WLS", "MAP")
KEYS = ("laser_a", "laser_b", "ultrasonic", "prior")   # NAMES, as readout keys

# The browser bench's parameters and their defaults (the lesson's settings).
PARAMS = {"estimator": "WLS", "sigma_ultrasonic": 1.00, "prior_mean": 9.50, "prior_sigma": 0.20}


def run(sigma_ultrasonic: float = 1.00, prior_mean: float = 9.50, prior_sigma: float = 0.20,
        estimator: str = "WLS") -> dict:
    """One setting of the bench.

    Parameters
    ----------
    sigma_ultrasonic : float
        Standard deviation of the ultrasonic reading, m (> 0).
    prior_mean, prior_sigma : float
        The prior ``N(prior_mean, prior_sigma^2)``, m; used by ``"MAP"`` only.
    estimator : {"OLS", "WLS", "MAP"}

    Returns
    -------
    dict
        ``estimate`` (m), ``sigma`` (m, or ``None`` for OLS), ``information``
        (1/m^2 per source, prior last, 0 where a source is not used),
        ``shares`` (fractions summing to 1), ``total_information``.
    """
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {ESTIMATORS}; got {estimator!r}")
    if sigma_ultrasonic <= 0 or prior_sigma <= 0:
        raise ValueError("standard deviations must be positive")
    H = np.ones((3, 1))
    z = np.array(READINGS)
    sig = np.array([LASER_SIGMA, LASER_SIGMA, float(sigma_ultrasonic)])
    if estimator == "OLS":
        x_hat, _ = wls(H, z)
        info = [1.0, 1.0, 1.0, 0.0]          # equal votes, in units of the unknown 1/sigma^2
        sigma = None
    elif estimator == "WLS":
        x_hat, P = wls(H, z, R=sig ** 2)
        info = list(1.0 / sig ** 2) + [0.0]
        sigma = math.sqrt(P[0, 0])
    else:
        x_hat, P = wls(H, z, R=sig ** 2, x0=[prior_mean], P0=[prior_sigma ** 2])
        info = list(1.0 / sig ** 2) + [1.0 / prior_sigma ** 2]
        sigma = math.sqrt(P[0, 0])
    total = float(sum(info))
    return {
        "estimator": estimator, "sigma_ultrasonic": float(sigma_ultrasonic),
        "prior_mean": float(prior_mean), "prior_sigma": float(prior_sigma),
        "readings": list(READINGS), "names": list(NAMES),
        "estimate": float(x_hat[0]), "sigma": sigma,
        "information": [float(v) for v in info],
        "shares": [float(v) / total for v in info],
        "total_information": total,
    }


def readouts(params: dict | None = None) -> dict:
    """What the browser bench shows: :func:`run`, one flat key per number.

    Parameters
    ----------
    params : dict, optional
        Any of ``PARAMS``; the rest take their defaults.

    Returns
    -------
    dict
        ``estimate`` (m), ``sigma`` (m; ``None`` for OLS), ``info_<source>``
        (1/m^2; for OLS, equal votes of 1) and ``share_<source>`` for each
        source in ``KEYS``, ``total_information``.

    Examples
    --------
    >>> round(readouts({"estimator": "WLS"})["estimate"], 2)
    10.01
    """
    p = merge_params(PARAMS, params)
    res = run(p["sigma_ultrasonic"], p["prior_mean"], p["prior_sigma"], p["estimator"])
    out = {"estimate": res["estimate"], "sigma": res["sigma"]}
    for key, info, share in zip(KEYS, res["information"], res["shares"], strict=True):
        out[f"info_{key}"] = info
        out[f"share_{key}"] = share
    out["total_information"] = res["total_information"]
    return out
