"""``python -m course.sims``: the readouts the browser must match, from the command line.

The values are checked against independent computations (closed forms, a hand
computation from the lesson's table, SciPy), not against the model's own output.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from scipy.stats import chi2

from course.paths import ROOT
from course.sims.registry import SIMS


def run(*args):
    return subprocess.run([sys.executable, "-m", "course.sims", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def readouts(name, **params):
    proc = run(name, "--params", json.dumps(params))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert list(out) == ["readouts"]
    return out["readouts"]


@pytest.mark.parametrize("name", sorted(SIMS))
def test_every_simulation_answers_with_plain_json_at_its_defaults(name):
    r = readouts(name)
    assert r and all(v is None or isinstance(v, (float, int, str)) for v in r.values())
    assert r == readouts(name, **SIMS[name].model().PARAMS), "defaults are the lesson's settings"


def test_information_stacking_is_the_weighted_mean_of_the_lessons_table():
    """WLS weights 100, 100, 1 (the lesson's table); MAP adds the prior's 1/0.05^2 = 400."""
    z, w = (10.20, 9.80, 12.00), (100.0, 100.0, 1.0)
    r = readouts("information-stacking", estimator="WLS")
    assert math.isclose(r["estimate"], sum(a * b for a, b in zip(z, w, strict=True)) / sum(w),
                        rel_tol=1e-12)
    assert math.isclose(r["sigma"], 1 / math.sqrt(201.0), rel_tol=1e-12)
    assert math.isclose(r["share_ultrasonic"], 1 / 201, rel_tol=1e-12)
    m = readouts("information-stacking", estimator="MAP", prior_sigma=0.05, prior_mean=9.5)
    num = sum(a * b for a, b in zip(z, w, strict=True)) + 400.0 * 9.5
    assert math.isclose(m["estimate"], num / 601.0, rel_tol=1e-12)
    assert math.isclose(m["info_prior"], 400.0, rel_tol=1e-12)
    o = readouts("information-stacking", estimator="OLS", sigma_ultrasonic=0.3)
    assert math.isclose(o["estimate"], sum(z) / 3, rel_tol=1e-12) and o["sigma"] is None


def test_propagation_readouts_follow_the_closed_forms():
    r, sr, sb_deg = 20.0, 0.05, 7.0
    out = readouts("propagation-bench", r_range=r, sigma_range=sr, sigma_bearing_deg=sb_deg)
    sb = math.radians(sb_deg)
    k = math.sqrt(chi2.ppf(0.95, 2))
    # J is a rotation times diag(1, r): the ellipse's semi-axes are k sr and k r sb
    assert math.isclose(out["axis_major"], k * r * sb, rel_tol=1e-9)
    assert math.isclose(out["axis_minor"], k * sr, rel_tol=1e-9)
    assert math.isclose(out["shift_exact"], r * (1 - math.exp(-sb * sb / 2)), rel_tol=1e-9)
    assert math.isclose(out["cross_range_sigma"], r * sb, rel_tol=1e-12)
    assert 0.0 <= out["inside_95"] <= 1.0


def test_meter_band_and_bartlett_threshold_are_the_textbook_ones():
    out = readouts("overconfidence-meter", N=200)
    assert math.isclose(out["bartlett"], 1.96 / math.sqrt(200), rel_tol=1e-12)
    lo, hi = chi2.ppf([0.025, 0.975], 200) / 200      # Wilson-Hilferty is within 1e-3 here
    assert abs(out["band_lo"] - lo) < 1e-3 and abs(out["band_hi"] - hi) < 1e-3
    assert out["nis_state"] in ("inside", "above", "below")
    assert out["white"] in ("white", "correlated")


def test_influence_values_at_ten_are_the_closed_forms():
    """The lesson's walk-through, r = 10 with delta = c = 1: rho, psi, w written out."""
    out = readouts("influence-functions", r=10.0)
    assert out["l2_rho"] == 50.0 and out["l2_psi"] == 10.0 and out["l2_w"] == 1.0
    assert out["huber_rho"] == 9.5 and out["huber_psi"] == 1.0 and out["huber_w"] == 0.1
    assert math.isclose(out["cauchy_rho"], 0.5 * math.log(101.0), rel_tol=1e-12)
    assert math.isclose(out["cauchy_psi"], 10.0 / 101.0, rel_tol=1e-12)
    assert math.isclose(out["cauchy_w"], 1.0 / 101.0, rel_tol=1e-12)


def test_fitting_bench_least_squares_is_polyfit_and_owns_half_the_pull():
    """The published points (the lab's frozen data): the L2 line is NumPy's polyfit; the lone
    opposite-sign outlier holds exactly half of both arms (the lesson's theorem); past delta
    its Huber pull is -delta; the two Cauchy starts agree, so the gap reads 0."""
    import numpy as np

    from irls_lab import bench_points

    x, z = bench_points()
    b, a = np.polyfit(x, z, 1)
    out = readouts("fitting-bench")
    assert math.isclose(out["l2_a"], a, rel_tol=1e-9) and math.isclose(out["l2_b"], b, rel_tol=1e-9)
    assert math.isclose(out["l2_share_intercept"], 0.5, rel_tol=1e-12)
    assert math.isclose(out["l2_share_slope"], 0.5, rel_tol=1e-12)
    assert out["huber_psi"] == -1.0 and out["point"] == 6.0 and out["y"] == z[6]
    assert out["basins"] == "one" and out["basin_gap"] == 0.0
    assert math.isclose(out["J_warm"], out["J_cold"], rel_tol=1e-12)
    cold = readouts("fitting-bench", c=0.2, cauchy_start="cold")
    assert cold["basins"] == "two" and cold["basin_gap"] > 1e-3


def test_list_names_every_simulation():
    proc = run("--list")
    assert proc.returncode == 0
    for name in SIMS:
        assert name in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["overconfidence-meter", "--params", '{"q_ratio": 0.5, "warp": 1}'], "unknown parameter"),
    (["overconfidence-meter", "--params", '{"N": 2.5}'], "integer"),
    (["overconfidence-meter", "--params", '{"rho": 1.0}'], "rho"),
    (["propagation-bench", "--params", "[1, 2]"], "JSON object"),
    (["propagation-bench", "--params", "{not json"], ""),
    (["information-stacking", "--params", '{"estimator": "GLS"}'], "estimator"),
    (["influence-functions", "--params", '{"delta": 0}'], "positive"),
    (["fitting-bench", "--params", '{"preset": "two_outliers"}'], "preset"),
    (["fitting-bench", "--params", '{"point": 14}'], "point"),
])
def test_bad_parameters_exit_2_with_a_message(args, message):
    proc = run(*args)
    assert proc.returncode == 2 and proc.stdout == ""
    assert message in proc.stderr


def test_an_unknown_simulation_is_refused():
    proc = run("fitting-bench-x")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr
