"""The Influence Functions model against closed forms: psi = rho', w = psi / r, the tails."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from course.sims import influence as inf


def closed(kernel, r, delta, c):
    """rho, psi, w written out from their definitions (independent of the lab)."""
    a = abs(r)
    if kernel == "l2":
        return 0.5 * r * r, r, 1.0
    if kernel == "huber":
        if a <= delta:
            return 0.5 * r * r, r, 1.0
        return delta * (a - 0.5 * delta), math.copysign(delta, r), delta / a
    u2 = (r / c) ** 2
    return 0.5 * c * c * math.log(1 + u2), r / (1 + u2), 1 / (1 + u2)


def test_plain_json_with_stable_keys():
    out = inf.run()
    assert json.loads(json.dumps(out, allow_nan=False)) == out
    assert set(out) == {"params", "at", "curves", "psi_limit", "psi_max"}
    assert set(out["at"]) == set(inf.KERNELS) and set(out["curves"]) == {"r", *inf.KERNELS}
    for k in inf.KERNELS:
        assert set(out["at"][k]) == set(inf.QUANTITIES) == set(out["curves"][k])
        for q in inf.QUANTITIES:
            assert len(out["curves"][k][q]) == len(out["curves"]["r"]) == inf.N_CURVE
    assert out["params"] == {"delta": 1.0, "c": 1.0, "r": 3.0, "r_max": 10.0, "n": inf.N_CURVE}


@pytest.mark.parametrize("delta,c,r", [(1.0, 1.0, 0.5), (1.0, 1.0, 2.0), (1.0, 1.0, 10.0),
                                       (1.345, 2.3849, -3.0), (0.2, 4.0, 0.0)])
def test_values_at_r_are_the_closed_forms(delta, c, r):
    out = inf.run(delta=delta, c=c, r=r)
    for k in inf.KERNELS:
        rho, psi, w = closed(k, r, delta, c)
        assert math.isclose(out["at"][k]["rho"], rho, rel_tol=1e-13, abs_tol=1e-15)
        assert math.isclose(out["at"][k]["psi"], psi, rel_tol=1e-13, abs_tol=1e-15)
        assert math.isclose(out["at"][k]["w"], w, rel_tol=1e-13)


@pytest.mark.parametrize("delta,c", [(1.0, 1.0), (0.5, 2.0), (2.0, 0.4)])
def test_psi_is_the_derivative_of_rho_on_the_curves(delta, c):
    out = inf.run(delta=delta, c=c, n=20001)
    r = np.array(out["curves"]["r"])
    for k in inf.KERNELS:
        rho, psi = np.array(out["curves"][k]["rho"]), np.array(out["curves"][k]["psi"])
        fd = (rho[2:] - rho[:-2]) / (r[2:] - r[:-2])               # central differences
        h = r[1] - r[0]              # at a kink of psi the central difference errs by <= h/2
        assert np.allclose(fd, psi[1:-1], atol=h), k
        smooth = np.abs(np.abs(r[1:-1]) - delta) > 2 * h
        assert np.allclose(fd[smooth], psi[1:-1][smooth], atol=1e-6), k


@pytest.mark.parametrize("delta,c", [(1.0, 1.0), (0.5, 2.0)])
def test_weight_is_psi_over_r_and_one_at_zero(delta, c):
    out = inf.run(delta=delta, c=c)
    r = np.array(out["curves"]["r"])
    for k in inf.KERNELS:
        psi, w = np.array(out["curves"][k]["psi"]), np.array(out["curves"][k]["w"])
        nz = r != 0
        assert np.allclose(w[nz], psi[nz] / r[nz], rtol=1e-12)
        assert w[~nz].tolist() == [1.0]


@pytest.mark.parametrize("delta,c", [(1.0, 1.0), (1.345, 2.3849)])
def test_limits_as_r_grows(delta, c):
    out = inf.run(delta=delta, c=c)
    for big in (1e4, 1e7):
        at = inf.run(delta=delta, c=c, r=big)["at"]
        assert at["l2"]["psi"] == big                                  # unbounded
        assert at["huber"]["psi"] == out["psi_limit"]["huber"] == delta
        assert math.isclose(big * at["cauchy"]["psi"], c * c, rel_tol=2 * (c / big) ** 2)
        assert at["cauchy"]["psi"] < 1.01 * c * c / big
    assert out["psi_limit"]["cauchy"] == 0.0 and out["psi_limit"]["l2"] is None
    fine = inf.run(delta=delta, c=c, r_max=5 * c, n=200001)["curves"]
    psi_c = np.abs(fine["cauchy"]["psi"])
    assert math.isclose(psi_c.max(), out["psi_max"]["cauchy"], rel_tol=1e-8)
    assert math.isclose(abs(fine["r"][int(np.argmax(psi_c))]), c, rel_tol=1e-3)
    assert np.abs(fine["huber"]["psi"]).max() == out["psi_max"]["huber"]


def test_readouts_are_the_values_at_r_flattened():
    params = {"delta": 1.5, "c": 0.7, "r": -4.2}
    flat = inf.readouts(params)
    at = inf.run(**params)["at"]
    assert flat == {f"{k}_{q}": at[k][q] for k in inf.KERNELS for q in inf.QUANTITIES}
    assert inf.readouts() == inf.readouts({"delta": 1.0, "c": 1.0, "r": 3.0})


@pytest.mark.parametrize("bad", [{"delta": 0.0}, {"c": -1.0}, {"r": math.inf}, {"r": math.nan}])
def test_bad_parameters_are_refused(bad):
    with pytest.raises(ValueError):
        inf.run(**bad)
    with pytest.raises(ValueError):
        inf.readouts(bad)


@pytest.mark.parametrize("bad", [{"r": "3"}, {"delta": True}])
def test_run_takes_numbers_only(bad):
    with pytest.raises(ValueError):
        inf.run(**bad)


def test_params_are_the_lesson_settings_and_the_control_defaults():
    assert inf.PARAMS == {"delta": 1.0, "c": 1.0, "r": 3.0}
    for name, spec in inf.CONTROLS.items():
        assert spec["min"] <= inf.PARAMS[name] <= spec["max"] and spec["label"]


def test_unknown_parameter_is_refused():
    with pytest.raises(ValueError):
        inf.readouts({"width": 1.0})
    with pytest.raises(ValueError):
        inf.run(n=2)
