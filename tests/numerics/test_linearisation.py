"""E[NEES] of the linearised polar-to-Cartesian pair: the closed form against two
independent computations.

* Quadrature: integrate over the Gaussian bearing error numerically (SciPy's
  ``quad``), with the range expectation done by hand (E[r~] = r,
  E[r~^2] = r^2 + sigma_r^2); no characteristic function involved.
* Sampling: the full 2-D NEES at a bearing of 30 deg through ``nis_lab.nis``, a
  different code path from the beam-frame formula (within 4 SE).

The issue's quoted values (issue 28: 2.00, 2.01, 3.17, 12.5; about 2.3 and 30
at 2 deg) are reproduced here as a consequence, not used to set anything.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from course.numerics.linearisation import nees_monte_carlo, polar_linearisation


def nees_by_quadrature(r: float, sr: float, sb: float) -> float:
    er2 = r * r + sr * sr

    def integrand(n: float) -> float:
        # E_r[(r~ cos n - r)^2] = r^2 (1 - cos n)^2 + sigma_r^2 cos^2 n, written with
        # 1 - cos n = 2 sin^2(n/2) so the quadrature does not cancel r^2 against itself
        along = r * r * (2 * math.sin(n / 2) ** 2) ** 2 + sr * sr * math.cos(n) ** 2
        cross = er2 * math.sin(n) ** 2
        return stats.norm.pdf(n, scale=sb) * (along / sr ** 2 + cross / (r * r * sb * sb))

    value, _ = integrate.quad(integrand, -12 * sb, 12 * sb, epsabs=0, epsrel=1e-12, limit=200)
    return value


SETTINGS = [(r, 0.02, sb) for r in (10.0, 100.0, 1000.0, 3000.0)
            for sb in (0.005, math.radians(2.0))] + [(10.0, 0.10, math.radians(25.0)),
                                                     (10.0, 0.02, math.radians(17.0))]


@pytest.mark.parametrize("r, sr, sb", SETTINGS)
def test_closed_form_equals_quadrature(r, sr, sb):
    assert polar_linearisation(r, sr, sb).nees == pytest.approx(nees_by_quadrature(r, sr, sb),
                                                                rel=1e-7)


@pytest.mark.parametrize("r, sr, sb", [(100.0, 0.02, 0.005), (1000.0, 0.02, 0.005),
                                       (100.0, 0.02, math.radians(2.0))])
def test_closed_form_equals_sampling(r, sr, sb):
    mc = nees_monte_carlo(r, sr, sb, 100_000, seed=11, bearing=math.radians(-70.0))
    assert abs(mc.mean - polar_linearisation(r, sr, sb).nees) < 4 * mc.se


def test_moments_by_hand_at_small_noise():
    """Leading terms: bias -r s/2, along-beam MSE sigma_r^2 + (3/4) r^2 s^2, cross r^2 s."""
    r, sr, sb = 1000.0, 0.02, 0.005
    p = polar_linearisation(r, sr, sb)
    s = sb * sb
    assert p.bias == pytest.approx(-r * s / 2, rel=1e-4)
    assert p.along_mse == pytest.approx(sr ** 2 + 0.75 * r * r * s * s, rel=1e-4)
    assert p.along_var - sr ** 2 == pytest.approx(r * r * s * s / 2, rel=1e-3)
    assert p.cross_ms == pytest.approx(r * r * s, rel=1e-4)
    assert p.criterion == pytest.approx(1.25)
    assert p.nees_small_noise == pytest.approx(2 + 0.75 * 1.25 ** 2)


def test_a_consistent_linearisation_has_nees_two_and_range_matters():
    near, far = polar_linearisation(10.0, 0.02, 0.005), polar_linearisation(3000.0, 0.02, 0.005)
    assert near.nees == pytest.approx(2.0, abs=1e-3)
    assert far.nees > 6 * near.nees                      # same bearing noise, 300x the range


def test_refuses_bad_inputs():
    with pytest.raises((TypeError, ValueError)):
        polar_linearisation(10.0, 0.0, 0.005)
    with pytest.raises((TypeError, ValueError)):
        polar_linearisation(10.0, 0.02, float("nan"))
    with pytest.raises((TypeError, ValueError)):
        nees_monte_carlo(10.0, 0.02, 0.005, 10.0, seed=1)
    assert np.isfinite(polar_linearisation(1e5, 1e-3, 1e-4).nees)
