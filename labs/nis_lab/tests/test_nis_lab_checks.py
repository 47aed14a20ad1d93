"""Public checks for nis_lab: the lesson's worked numbers, and the rules of the API.

Each check states the claim it tests.  They are a self-check, not the grade:
the hidden suite checks the same functions far more thoroughly (shapes,
dtypes, stacks of covariances, edge cases, randomised properties, scaling).
"""

import numpy as np
import pytest

from nis_lab import gate_batch, nis, nis_band, nis_band_wh, rolling_nis, whiten, whiteness

P_2X2 = [[0.0100, 0.0040], [0.0040, 0.0025]]


def test_the_2cm_claim_scores_400():
    """sigma = 2 cm reported, 40 cm observed: NIS = (0.40 / 0.02)^2 = 400, for scalar and (1, 1) S."""  # noqa: E501  (a check's name is its docstring's first line)
    for S in (0.02 ** 2, [[0.02 ** 2]]):
        value = nis(0.40, S)
        assert isinstance(value, float), (
            f"nis of one innovation should be a Python float, got {type(value)}")
        assert value == pytest.approx(400.0, rel=1e-12), (
            f"the 2 cm claim should score NIS = 400 (20x overconfident in sigma); got {value}")


def test_whitening_reads_the_error_in_sigmas():
    """P = [[0.01, 0.004], [0.004, 0.0025]], e = (-0.12, 0.15): u = (-1.2, 6.6) and u @ u = NIS = 45."""  # noqa: E501  (a check's name is its docstring's first line)
    u = whiten([-0.12, 0.15], P_2X2)
    assert u.shape == (2,), (
        f"one innovation in, one whitened vector out: expected shape (2,), got {u.shape}")
    assert u == pytest.approx([-1.2, 6.6], abs=1e-9), (
        f"forward substitution with L = [[0.10, 0], [0.04, 0.03]] gives (-1.2, 6.6); got {u}")
    assert nis([-0.12, 0.15], P_2X2) == pytest.approx(45.0, abs=1e-9), "NIS should equal u @ u = 45"


def test_a_covariance_that_is_not_positive_definite_raises():
    """An indefinite S must raise numpy.linalg.LinAlgError, never produce a number."""
    with pytest.raises(np.linalg.LinAlgError):
        nis([1.0, 1.0], [[1.0, 2.0], [2.0, 1.0]])


def test_mismatched_shapes_raise_value_error():
    """A 2-vector innovation with a 3x3 covariance is a ValueError."""
    with pytest.raises(ValueError):
        nis([1.0, 2.0], np.eye(3))


def test_band_on_the_window_mean():
    """N = 50, m = 1: the 95 % band on the mean NIS is [0.647, 1.428]; m = 2 centres on 2."""
    lo, hi = nis_band(50, 1)
    assert (round(lo, 3), round(hi, 3)) == (0.647, 1.428), (
        f"chi2(50) quantiles 32.36 and 71.42 divided by N = 50 give [0.647, 1.428]; got [{lo}, "
        f"{hi}]")
    lo2, hi2 = nis_band(50, 2)
    assert lo2 < 2.0 < hi2 and (round(lo2, 3), round(hi2, 3)) == (1.484, 2.591), (
        "for m = 2 use N m = 100 degrees of freedom and divide by N, not N m")
    wh = nis_band_wh(50, 1)
    assert wh == pytest.approx((lo, hi), abs=1e-3), (
        "Wilson-Hilferty should match chi2 to about 1e-3 here")


def test_rolling_window_convicts_the_overconfident_filter():
    """Fifty identical 2 cm claims: one complete window, mean NIS 400, outside the band."""
    out = rolling_nis(np.full((50, 1), 0.40), [[0.0004]], N=50)
    # np.asarray: this check judges the numbers (the field types are the hidden suite's)
    k, inside = np.asarray(out.k).tolist(), np.asarray(out.inside).tolist()
    assert (k, inside) == ([50], [False]), (
        f"one window ending at update 50, flagged outside the band; got k={out.k}, "
        f"inside={out.inside}")
    assert out.mean[0] == pytest.approx(400.0, rel=1e-12)


def test_eight_innovations_cannot_convict():
    """rho1 = 0.4413 / 0.6890 = 0.6405 < 1.96 / sqrt(8) = 0.6930: eight samples say 'white'."""
    y8 = np.array([31, 28, 33, 25, -30, -27, -31, -29]) / 100.0
    out = whiteness(y8)
    assert out.rho1 == pytest.approx(0.6405, abs=5e-5), (
        f"lag-1 autocorrelation should be 0.6405; got {out.rho1}")
    assert out.threshold == pytest.approx(0.6930, abs=5e-5), (
        "the Bartlett threshold is 1.96 / sqrt(N)")
    assert out.is_white is True, "0.6405 sits below 0.6930: too few samples to convict"


def test_gate_keeps_1p6_sigma_and_rejects_3_sigma():
    """S = diag(0.04, 0.01): y = (0.30, 0.05) has d2 = 2.50 (kept); y = (0.60, 0.05) has 9.25 (rejected)."""  # noqa: E501  (a check's name is its docstring's first line)
    d2, keep = gate_batch([[0.30, 0.05], [0.60, 0.05]], [[0.04, 0.0], [0.0, 0.01]])
    assert d2 == pytest.approx([2.50, 9.25], abs=1e-9), f"squared Mahalanobis distances; got {d2}"
    assert np.asarray(keep).tolist() == [True, False], (
        "the 95 % gate for m = 2 sits at chi2 = 5.991")
