"""Chapter 3's robust numerics against closed forms, independent quadrature and hand derivations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from course.numerics import robust as R
from irls_lab import irls, line_design, robust_cost
from irls_lab.kernels import get_kernel

EXTRA = (R.TUKEY, R.GEMAN_MCCLURE)
GRID = np.concatenate([np.linspace(-9.7, -0.1, 97), np.linspace(0.1, 9.7, 97)])


@pytest.mark.parametrize("k", EXTRA, ids=lambda k: k.name)
@pytest.mark.parametrize("c", [0.7, 1.0, 2.5])
def test_values_at_zero(k, c):
    assert k.rho(0.0, c) == 0.0 and k.psi(0.0, c) == 0.0
    assert k.weight(0.0, c) == 1.0 and k.dpsi(0.0, c) == 1.0


@pytest.mark.parametrize("k", EXTRA, ids=lambda k: k.name)
@pytest.mark.parametrize("c", [0.7, 1.0, 2.5])
def test_psi_is_rho_prime_and_dpsi_is_psi_prime(k, c):
    h = 1e-6
    r = GRID[np.abs(np.abs(GRID) - c) > 1e-3]          # away from Tukey's kink at |r| = c
    fd_psi = (k.rho(r + h, c) - k.rho(r - h, c)) / (2 * h)
    fd_dpsi = (k.psi(r + h, c) - k.psi(r - h, c)) / (2 * h)
    assert np.allclose(fd_psi, k.psi(r, c), atol=1e-7)
    assert np.allclose(fd_dpsi, k.dpsi(r, c), atol=1e-6)


@pytest.mark.parametrize("k", EXTRA, ids=lambda k: k.name)
def test_weight_is_psi_over_r(k):
    assert np.allclose(k.weight(GRID, 1.3), k.psi(GRID, 1.3) / GRID, rtol=1e-13, atol=0)


def test_tukey_rejects_exactly_beyond_c_and_gm_falls_like_inverse_cube():
    r = np.array([4.7, 10.0, 1e3, 1e6])
    assert np.all(R.tukey_psi(r, 4.685) == 0.0) and np.all(R.tukey_weight(r, 4.685) == 0.0)
    assert np.all(R.tukey_rho(r, 4.685) == 4.685 ** 2 / 6)
    c = 1.7
    for big in (1e4, 1e6):
        assert math.isclose(big ** 3 * R.geman_mcclure_psi(big, c), c ** 4, rel_tol=1e-7)


@pytest.mark.parametrize("k,peak", [
    (R.TUKEY, lambda c: (c / math.sqrt(5)) * (4 / 5) ** 2),          # psi' = 0 at u^2 = 1/5
    (R.GEMAN_MCCLURE, lambda c: (c / math.sqrt(3)) * (3 / 4) ** 2),  # psi' = 0 at u^2 = 1/3
], ids=["tukey", "geman-mcclure"])
def test_properties_match_the_functions(k, peak):
    c = 2.0
    fine = np.linspace(0, 20, 200001)
    assert math.isclose(np.abs(k.psi(fine, c)).max(), peak(c), rel_tol=1e-8)
    assert k.bounded and k.redescending and not k.convex
    assert np.min(k.dpsi(fine, c)) < 0                       # rho'' < 0 somewhere: not convex
    assert abs(k.psi(1e7, c)) < 1e-9


def test_the_lab_irls_fits_with_the_new_records():
    """Tukey from the consensus start on the four points: the outlier's weight is exactly 0."""
    H = line_design([0.0, 1.0, 2.0, 3.0])
    out = irls(H, [1.0, 3.0, 5.0, 0.0], R.TUKEY, 4.685, theta0=[1.0, 2.0], scale=1.0)
    assert np.allclose(out.theta, [1.0, 2.0], atol=1e-12) and out.w[3] == 0.0


# -- efficiency ------------------------------------------------------------

def huber_closed_form(k):
    inside = 2 * norm.cdf(k) - 1
    return inside ** 2 / (inside - 2 * k * norm.pdf(k) + 2 * k * k * norm.sf(k))


def trapezoid_efficiency(k, tune):
    """The same two expectations by a fine trapezoid rule: an independent quadrature."""
    t = np.linspace(-12, 12, 2_400_001)
    phi = np.exp(-0.5 * t * t) / math.sqrt(2 * math.pi)
    a = np.trapezoid(k.dpsi(t, tune) * phi, t)
    b = np.trapezoid(k.psi(t, tune) ** 2 * phi, t)
    return a * a / b


@pytest.mark.parametrize("k", [0.5, 1.0, 1.345, 2.0, 3.0])
def test_huber_efficiency_matches_its_closed_form(k):
    assert math.isclose(R.efficiency("huber", k), huber_closed_form(k), rel_tol=1e-9)


@pytest.mark.parametrize("name", ["cauchy", "tukey", "geman-mcclure"])
@pytest.mark.parametrize("tune", [1.0, 3.0])
def test_other_efficiencies_match_a_trapezoid_rule(name, tune):
    k = {"tukey": R.TUKEY, "geman-mcclure": R.GEMAN_MCCLURE}.get(name) or get_kernel(name)
    assert math.isclose(R.efficiency(k, tune), trapezoid_efficiency(k, tune), rel_tol=1e-6)


def test_least_squares_is_fully_efficient():
    assert math.isclose(R.efficiency("l2", 1.0), 1.0, rel_tol=1e-12)


@pytest.mark.parametrize("kernel,published", [("huber", "1.345"), ("cauchy", "2.3849"),
                                               (R.TUKEY, "4.685")])
def test_95_percent_constants_are_the_published_ones(kernel, published):
    """Huber (1981) 1.345, Holland and Welsch (1977) 2.3849 and 4.685, to their printed digits."""
    decimals = len(published.split(".")[1])
    assert round(R.tuning_constant(kernel), decimals) == float(published)


def test_tuning_constant_hits_its_target_on_the_closed_form():
    for target in (0.90, 0.95, 0.99):
        assert math.isclose(huber_closed_form(R.tuning_constant("huber", target)), target,
                            abs_tol=1e-10)
    with pytest.raises(ValueError):
        R.tuning_constant("huber", 1.0)


# -- Barron ----------------------------------------------------------------

def test_barron_special_cases():
    r, c = np.linspace(-6, 6, 121), 0.8
    x2 = (r / c) ** 2
    assert np.allclose(R.barron_rho(r, 2.0, c), 0.5 * x2)
    assert np.allclose(R.barron_rho(r, 1.0, c), np.sqrt(x2 + 1) - 1)
    assert np.allclose(R.barron_rho(r, 0.0, c), np.log(0.5 * x2 + 1))
    assert np.allclose(R.barron_rho(r, -2.0, c), 2 * x2 / (x2 + 4))
    assert np.allclose(R.barron_rho(r, -math.inf, c), 1 - np.exp(-0.5 * x2))


def test_barron_limits_are_continuous():
    r = np.linspace(-5, 5, 51)
    for a in (0.0, 2.0):
        for eps in (1e-6, -1e-6):
            assert np.allclose(R.barron_rho(r, a + eps, 1.0), R.barron_rho(r, a, 1.0), atol=1e-5)
    assert np.allclose(R.barron_rho(r, -1e4, 1.0), R.barron_rho(r, -math.inf, 1.0), atol=1e-3)


def test_barron_maps_onto_the_lab_cauchy_and_onto_geman_mcclure():
    r, c = np.linspace(-8, 8, 161), 1.3
    cauchy = get_kernel("cauchy").rho(r, c)
    assert np.allclose(c ** 2 / 2 * R.barron_rho(r, 0.0, c / math.sqrt(2)), cauchy, rtol=1e-12)
    assert np.allclose(c ** 2 / 4 * R.barron_rho(r, -2.0, c / 2), R.geman_mcclure_rho(r, c),
                       rtol=1e-12)


# -- GNC ---------------------------------------------------------------------

FOUR_H = line_design([0.0, 1.0, 2.0, 3.0])
FOUR_Z = np.array([1.0, 3.0, 5.0, 0.0])


def test_gnc_tls_finds_the_three_collinear_points():
    """By hand: the only line with three zero residuals is z = 1 + 2x; the fourth is 7 off."""
    out = R.gnc_tls(FOUR_H, FOUR_Z, 1.0)
    assert out.converged
    assert np.allclose(out.theta, [1.0, 2.0], atol=1e-9)
    assert np.array_equal(out.w, [1.0, 1.0, 1.0, 0.0])
    assert np.allclose(out.mu[1:] / out.mu[:-1], 1.4)
    r2max = np.max((FOUR_Z - FOUR_H @ np.array([2.4, -0.1])) ** 2)      # OLS residuals
    assert math.isclose(out.mu[0], 1.0 / (2 * r2max - 1.0))


def test_gnc_tls_on_a_contaminated_line():
    rng = np.random.default_rng(0)
    x = np.linspace(0, 10, 60)
    z = 1 + 2 * x + 0.1 * rng.standard_normal(60)
    bad = rng.choice(60, 18, replace=False)
    z[bad] += rng.uniform(3, 30, 18) * rng.choice([-1, 1], 18)
    out = R.gnc_tls(line_design(x), z / 0.1, 3.0)           # whitened: sigma = 0.1
    assert np.allclose(out.theta * 0.1, [1.0, 2.0], atol=0.1)
    assert set(np.flatnonzero(out.w == 0.0)) == set(bad)


def test_gnc_on_clean_data_is_least_squares():
    out = R.gnc_tls(FOUR_H, [1.0, 3.0, 5.0, 7.0], 1.0)
    assert np.allclose(out.theta, [1.0, 2.0]) and out.mu.size == 0


# -- the flat Huber region ----------------------------------------------------

def test_flat_region_of_the_four_points():
    """By hand: r0, r3 <= -1 and r1, r2 >= 1 cut out the triangle (2, 0), (2, -1/3), (2.5, -1/2)."""
    out = R.huber_flat_region(FOUR_H, FOUR_Z, 1.0, [-1, 1, 1, -1])
    expected = {(2.0, 0.0), (2.0, -1 / 3), (2.5, -0.5)}
    got = {tuple(np.round(v, 12)) for v in out.vertices}
    assert got == {tuple(np.round(v, 12)) for v in expected}
    assert math.isclose(out.area, 1 / 12, rel_tol=1e-9)
    for th in [*out.vertices, out.vertices.mean(axis=0)]:
        assert math.isclose(robust_cost(FOUR_H, FOUR_Z, th, "huber", 1.0), out.cost, rel_tol=1e-12)
    assert out.cost == 5.0


def test_flat_region_is_the_whole_minimiser_set_on_a_grid():
    """Every grid fit whose Huber cost is at the minimum lies in the polygon."""
    out = R.huber_flat_region(FOUR_H, FOUR_Z, 1.0, [-1, 1, 1, -1])
    A, B = np.meshgrid(np.linspace(1.5, 3.0, 151), np.linspace(-1.0, 0.5, 151))
    pts = np.column_stack([A.ravel(), B.ravel()])
    J = np.array([robust_cost(FOUR_H, FOUR_Z, p, "huber", 1.0) for p in pts])
    assert J.min() >= out.cost - 1e-12
    s = np.array([-1, 1, 1, -1])
    inside = np.all(s * (FOUR_Z - pts @ FOUR_H.T) >= 1.0 - 1e-12, axis=1)
    assert np.array_equal(J <= out.cost + 1e-12, inside)


def test_flat_region_refuses_unbalanced_signs():
    with pytest.raises(ValueError):
        R.huber_flat_region(FOUR_H, FOUR_Z, 1.0, [1, 1, 1, -1])


# -- RANSAC -------------------------------------------------------------------

def test_ransac_trials_meets_its_confidence():
    k = R.ransac_trials(0.99, 0.6, 5)
    assert math.ceil(k) == 57
    assert math.isclose((1 - 0.6 ** 5) ** k, 0.01, rel_tol=1e-12)
    with pytest.raises(ValueError):
        R.ransac_trials(1.0, 0.5, 2)
