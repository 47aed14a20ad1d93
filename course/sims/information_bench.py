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
inputs and reads off the outputs.  Plain floats in, a plain dict out.
"""

from __future__ import annotations

import math

import numpy as np

from course.validate import one_of, positive_float
from wls_lab import wls

READINGS = (10.20, 9.80, 12.00)          # laser A, laser B, ultrasonic (m)
LASER_SIGMA = 0.10                       # m
NAMES = ("laser A", "laser B", "ultrasonic", "prior")
ESTIMATORS = ("OLS", "WLS", "MAP")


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
    one_of(estimator, "estimator", ESTIMATORS)
    sigma_ultrasonic = positive_float(sigma_ultrasonic, "sigma_ultrasonic")
    prior_sigma = positive_float(prior_sigma, "prior_sigma")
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
