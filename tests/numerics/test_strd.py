"""The committed StRD files reproduce their certified values; the solvers are the labs'
in float64."""

from __future__ import annotations

import math

import numpy as np
import pytest

from course.numerics import strd


def test_longley_rows_reproduce_the_certified_fit():
    d = strd.load("Longley")
    assert d["H"].shape == (16, 7)
    theta = strd.solve_qr(d["H"], d["z"])
    assert strd.digits_kept(theta, d["theta_cert"]) >= 8
    r = d["z"] - d["H"] @ theta
    assert math.isclose(float(r @ r), d["certified"]["residual_sum_of_squares"], rel_tol=1e-8)
    s = math.sqrt(float(r @ r) / (16 - 7))
    assert math.isclose(s, d["certified"]["residual_standard_deviation"], rel_tol=1e-8)


def test_wampler1_is_its_definition():
    d = strd.load("Wampler1")
    x = d["H"][:, 1]
    assert np.array_equal(x, np.arange(21.0))
    assert np.array_equal(d["z"], d["H"].sum(axis=1))          # all coefficients 1
    assert np.all(d["z"] < 2 ** 24)                             # exact in float32
    assert np.array_equal(d["z"].astype(np.float32).astype(float), d["z"])


@pytest.mark.parametrize("name", ["Longley", "Wampler1"])
def test_float64_solvers_are_the_lab_solvers(name):
    from wls_lab import wls, wls_sqrt

    d = strd.load(name)
    ne, qr = strd.solve_normal(d["H"], d["z"]), strd.solve_qr(d["H"], d["z"])
    # same factorisations, same arithmetic order: agree far below the benchmark's error
    assert np.allclose(ne, wls(d["H"], d["z"])[0], rtol=1e-6)
    assert np.allclose(qr, wls_sqrt(d["H"], d["z"], 1.0)[0], rtol=1e-9)
    assert np.allclose(strd.solve_svd(d["H"], d["z"]), qr, rtol=1e-6)


def test_digits_kept_scale():
    c = np.array([1.0, 2.0])
    assert math.isclose(strd.digits_kept([1.001, 2.0], c), 3.0, rel_tol=1e-9)
    assert strd.digits_kept(None, c) == 0.0
    assert strd.digits_kept([5.0, 2.0], c) == 0.0
    assert strd.digits_kept(c, c) > 15


def test_float32_keeps_fewer_digits_than_float64_on_every_solver():
    d = strd.load("Wampler1")
    for fn in strd.SOLVERS.values():
        assert strd.digits_kept(fn(d["H"], d["z"], np.float32), d["theta_cert"]) < \
            strd.digits_kept(fn(d["H"], d["z"]), d["theta_cert"])
