"""Is a linearised polar-to-Cartesian conversion consistent?  E[NEES] in closed form.

A return at range ``r`` (noise ``sigma_range``) and bearing ``theta`` (noise
``sigma_bearing``, radians), both Gaussian and independent, is converted with
the linearised mean ``f(r, theta)`` and covariance ``J Sigma J^T`` (Chapters 1
and 5).  How wrong that pair is shows in the expected NEES of the true point
against it: ``m = 2`` when the pair is consistent.

Work in the beam frame (the NEES does not change under the rotation by
``theta``): ``x_b = r~ cos(n)``, ``y_b = r~ sin(n)`` with ``r~ = r + n_r`` and
``n`` the bearing error, and the linearised pair is ``(r, 0)`` with
``diag(sigma_r^2, r^2 s)``, ``s = sigma_bearing^2``.  For a Gaussian ``n`` the
characteristic function gives ``E[cos n] = exp(-s/2)``, ``E[sin n] = 0``,
``E[cos^2 n] = (1 + exp(-2s))/2``, ``E[sin^2 n] = (1 - exp(-2s))/2``,
``E[sin n cos n] = 0``; with ``E[r~] = r`` and ``E[r~^2] = r^2 + sigma_r^2``:

* bias along the beam ``E[x_b] - r = r (exp(-s/2) - 1) ~ -r s / 2``;
* ``E[(x_b - r)^2] = r^2 (expm1(-2s)/2 - 2 expm1(-s/2)) + sigma_r^2 (1 + exp(-2s))/2
  ~ sigma_r^2 + (3/4) r^2 s^2``: the squared bias ``r^2 s^2 / 4`` plus the
  along-beam variance ``r^2 s^2 / 2`` that ``J Sigma J^T`` misses;
* ``E[y_b^2] = (r^2 + sigma_r^2)(1 - exp(-2s))/2 ~ r^2 s``, and
  ``E[(x_b - r) y_b] = 0``, so the NEES splits into the two axes:

``E[NEES] = E[(x_b - r)^2] / sigma_r^2 + E[y_b^2] / (r^2 s) ~ 2 + (3/4) c^2``,
with ``c = r s / sigma_r`` the converted-measurement criterion: the mean shift
in units of the along-beam sigma, which grows with range.  (``expm1`` keeps the
``s^2`` terms, which cancel to 1e-10 of ``r^2`` for a lidar, accurate.)

:func:`nees_monte_carlo` checks the closed form by sampling the exact map
through :mod:`course.numerics.propagation` and the shared NIS of ``nis_lab``, at
any bearing, without the beam frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from course.numerics import propagation as pr
from course.validate import positive_float, positive_int
from nis_lab import nis

__all__ = ["PolarLinearisation", "NeesSample", "polar_linearisation", "nees_monte_carlo"]


@dataclass(frozen=True)
class PolarLinearisation:
    """Exact moments of the polar-to-Cartesian map against its linearisation.

    Attributes
    ----------
    r_range, sigma_range : float
        Range and its standard deviation, m.
    sigma_bearing : float
        Bearing standard deviation, rad.
    bias : float
        Along-beam mean shift E[x_b] - r, m (negative: towards the sensor).
    along_mse : float
        E[(x_b - r)^2], m^2 (the linearisation claims sigma_range^2).
    cross_ms : float
        E[y_b^2], m^2 (the linearisation claims (r sigma_bearing)^2).
    nees : float
        E[NEES] of the true point against the linearised mean and covariance
        (2 when consistent).
    """

    r_range: float
    sigma_range: float
    sigma_bearing: float
    bias: float
    along_mse: float
    cross_ms: float
    nees: float

    @property
    def criterion(self) -> float:
        """r sigma_bearing^2 / sigma_range: twice the mean shift in along-beam sigmas."""
        return self.r_range * self.sigma_bearing ** 2 / self.sigma_range

    @property
    def bias_in_sigma_r(self) -> float:
        """|mean shift| / sigma_range."""
        return abs(self.bias) / self.sigma_range

    @property
    def along_var(self) -> float:
        """Exact along-beam variance, m^2."""
        return self.along_mse - self.bias ** 2

    @property
    def nees_small_noise(self) -> float:
        """The leading terms 2 + (3/4) criterion^2 (small sigma_bearing)."""
        return 2.0 + 0.75 * self.criterion ** 2


def polar_linearisation(r_range: float, sigma_range: float,
                        sigma_bearing: float) -> PolarLinearisation:
    """Closed-form E[NEES] and along-beam moments (module docstring) for one setting.

    Parameters
    ----------
    r_range : float
        Range, m (> 0).
    sigma_range : float
        Range standard deviation, m (> 0).
    sigma_bearing : float
        Bearing standard deviation, **rad** (> 0).

    Examples
    --------
    >>> round(polar_linearisation(1000.0, 0.02, 0.005).nees, 2)
    3.17
    """
    r = positive_float(r_range, "r_range")
    sr = positive_float(sigma_range, "sigma_range")
    sb = positive_float(sigma_bearing, "sigma_bearing")
    s = sb * sb
    er2 = r * r + sr * sr
    along_mse = r * r * (0.5 * math.expm1(-2 * s) - 2 * math.expm1(-s / 2)) \
        + sr * sr * 0.5 * (1 + math.exp(-2 * s))
    cross_ms = -0.5 * er2 * math.expm1(-2 * s)
    return PolarLinearisation(r_range=r, sigma_range=sr, sigma_bearing=sb,
                              bias=r * math.expm1(-s / 2), along_mse=along_mse,
                              cross_ms=cross_ms,
                              nees=along_mse / (sr * sr) + cross_ms / (r * r * s))


@dataclass(frozen=True)
class NeesSample:
    """Sampled mean NEES with its standard error (n samples)."""

    mean: float
    se: float
    n: int


def nees_monte_carlo(r_range: float, sigma_range: float, sigma_bearing: float, n: int,
                     seed: int, bearing: float = math.radians(30.0)) -> NeesSample:
    """Mean NEES of ``n`` seeded samples of the exact map against ``f(mean)`` and
    ``J Sigma J^T`` at ``bearing`` (rad); ranges in m, ``sigma_bearing`` in rad."""
    n = positive_int(n, "n")
    xy = pr.push_through(r_range, bearing, sigma_range, sigma_bearing, n, seed)
    P = pr.propagate(pr.polar_covariance(sigma_range, sigma_bearing),
                     pr.jacobian_polar(r_range, bearing))
    d2 = nis(xy - pr.polar_to_xy(r_range, bearing), P)
    return NeesSample(mean=float(d2.mean()), se=float(d2.std(ddof=1) / math.sqrt(n)), n=n)
