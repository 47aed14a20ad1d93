"""The Robust Fitting Bench model: plain data, the lab's solves, and the closed forms.

Expected values come from independent computations: NumPy's ``polyfit`` and
``linalg.solve`` for the least-squares and frozen-offset closed forms, SciPy's
``least_squares`` for the Huber and Cauchy fits, the definitions of the shares
written out here, and the lesson's own statements (the 50 % lock, the
``x_k / xbar_psi`` identity).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from oracles import robust_fit

import irls_lab as il
from course.sims import fitting_bench as fb

TOP_KEYS = {"inputs", "x", "y", "point", "fits", "basin"}
INPUT_KEYS = {"preset", "delta", "c", "point", "y", "cauchy_start", "clamp", "iters", "tol"}
FIT_KEYS = {"a", "b", "residual", "psi", "weight", "share_intercept", "share_slope", "sum_abs_psi",
            "sum_abs_x_psi", "xbar_psi", "leverage", "sum_w", "mean_weight", "cost", "sweeps",
            "converged"}
BASIN_KEYS = {"c", "start_line", "warm", "cold", "gap", "two_basins", "gap_tol"}
SOLVE_KEYS = {"a", "b", "cost", "sweeps", "converged"}


def _line(x, y):
    """Least squares by NumPy's polynomial fit: (intercept, slope)."""
    b, a = np.polyfit(x, y, 1)
    return np.array([a, b])


def _scipy_fit(x, y, loss, scale, x0):
    """SciPy's robust fit of a line, driven to convergence (tests/oracles.py)."""
    return robust_fit(np.column_stack([np.ones_like(x), x]), y, loss, scale, x0).x


# ----------------------------------------------------------------- plain data
@pytest.mark.parametrize("kw", [{}, {"preset": "reset"}, {"preset": "outlier_far_end", "c": 0.3},
                                {"cauchy_start": "cold", "c": 0.2, "y": -30.0}])
def test_a_frame_is_json_with_stable_keys(kw):
    out = fb.run(**kw)
    again = json.loads(json.dumps(out))
    assert again == out
    assert set(out) == TOP_KEYS and set(out["inputs"]) == INPUT_KEYS
    assert set(out["fits"]) == set(fb.ESTIMATORS)
    for fit in out["fits"].values():
        assert set(fit) == FIT_KEYS
    assert set(out["basin"]) == BASIN_KEYS
    assert set(out["basin"]["warm"]) == SOLVE_KEYS == set(out["basin"]["cold"])
    assert len(out["x"]) == len(out["y"]) == 14


def test_the_same_inputs_give_the_same_frame():
    assert json.dumps(fb.run(c=0.4, y=2.0)) == json.dumps(fb.run(c=0.4, y=2.0))


def test_presets_are_the_published_points():
    x, y = il.bench_points()
    xr, yr = il.bench_points(clean=True)
    px, py = fb.preset_points("throw_one_outlier")
    assert np.array_equal(px, x) and np.array_equal(py, y)
    px, py = fb.preset_points("reset")
    assert np.array_equal(py, yr)
    px, py = fb.preset_points("outlier_far_end")
    moved = np.flatnonzero(py != yr)
    assert moved.tolist() == [fb.FAR_END_POINT] and px[fb.FAR_END_POINT] == px.max()
    assert math.isclose(yr[fb.FAR_END_POINT] - py[fb.FAR_END_POINT], fb.FAR_END_PULL)


def test_preset_arrays_are_fresh():
    x, y = fb.preset_points("reset")
    y[:] = 0.0
    assert fb.preset_points("reset")[1][0] != 0.0


# ------------------------------------------------------------ against irls_lab
def test_the_chain_is_the_labs_irls_warm_started():
    out = fb.run("throw_one_outlier", delta=0.8, c=0.7)
    x, y = fb.preset_points()
    H = il.line_design(x)
    th2 = il.weighted_lstsq(H, y, np.ones(14))
    th_h = il.irls(H, y, "huber", 0.8, theta0=th2, scale=1.0, iters=fb.SWEEPS, tol=fb.TOL).theta
    th_c = il.irls(H, y, "cauchy", 0.7, theta0=th_h, scale=1.0, iters=fb.SWEEPS, tol=fb.TOL).theta
    for name, th in (("l2", th2), ("huber", th_h), ("cauchy", th_c)):
        assert out["fits"][name]["a"] == pytest.approx(th[0], abs=1e-12)
        assert out["fits"][name]["b"] == pytest.approx(th[1], abs=1e-12)


def test_fits_agree_with_independent_solvers():
    """polyfit for L2, SciPy least_squares for Huber and Cauchy (f_scale is delta / c)."""
    for preset in fb.PRESETS:
        out = fb.run(preset, delta=1.0, c=1.0)
        x, y = fb.preset_points(preset)
        l2 = _line(x, y)
        hub = _scipy_fit(x, y, "huber", 1.0, l2)
        cau = _scipy_fit(x, y, "cauchy", 1.0, hub)
        for name, ref in (("l2", l2), ("huber", hub), ("cauchy", cau)):
            assert [out["fits"][name]["a"], out["fits"][name]["b"]] == pytest.approx(ref, abs=1e-7)


def test_the_basin_readout_is_the_labs_basin_gap():
    out = fb.run(c=0.3)
    x, y = fb.preset_points()
    H = il.line_design(x)
    huber = np.array([out["fits"]["huber"]["a"], out["fits"]["huber"]["b"]])
    g = il.basin_gap(H, y, 0.3, huber, il.two_point_line(x, y, 6, 7))
    gap = g.gap
    assert out["basin"]["gap"] == pytest.approx(gap, rel=1e-12)
    assert out["basin"]["two_basins"] is True


def test_costs_and_gap_follow_their_definitions():
    out = fb.run(c=0.2, cauchy_start="cold")
    x, y = np.array(out["x"]), np.array(out["y"])
    for side in ("warm", "cold"):
        s = out["basin"][side]
        r = y - s["a"] - s["b"] * x
        J = float(np.sum(0.02 * np.log1p((r / 0.2) ** 2)))          # (c^2 / 2) log(1 + (r/c)^2)
        assert s["cost"] == pytest.approx(J, rel=1e-12)
    Ja, Jb = out["basin"]["warm"]["cost"], out["basin"]["cold"]["cost"]
    assert out["basin"]["gap"] == pytest.approx(abs(Ja - Jb) / min(Ja, Jb), rel=1e-12)
    # the displayed Cauchy line is the cold solve
    assert out["fits"]["cauchy"]["b"] == pytest.approx(out["basin"]["cold"]["b"], abs=1e-12)


def test_the_cold_start_is_the_line_through_the_point_and_its_neighbour():
    for preset, k, j in (("throw_one_outlier", 6, 7), ("outlier_far_end", 13, 12)):
        out = fb.run(preset)
        x, y = np.array(out["x"]), np.array(out["y"])
        a, b = out["basin"]["start_line"]["a"], out["basin"]["start_line"]["b"]
        assert a + b * x[k] == pytest.approx(y[k], abs=1e-12)
        assert a + b * x[j] == pytest.approx(y[j], abs=1e-12)


def test_huber_batch_is_fit_for_fit_the_labs_irls():
    Z = fb.clean_draws(5, seed=3)
    out = fb.huber_batch(Z, 0.35)
    H = il.line_design(fb.preset_points("reset")[0])
    for z, th, w in zip(Z, out["theta"], out["w"], strict=True):
        ref = il.irls(H, z, "huber", 0.35, scale=1.0, iters=fb.SWEEPS, tol=fb.TOL)
        assert np.allclose(th, ref.theta, atol=1e-12) and np.allclose(w, ref.w, atol=1e-12)
    assert np.allclose(out["mean_weight"], out["w"].mean(axis=1))


# -------------------------------------------------------------- closed forms
def _shares_by_hand(x, y, theta, psi):
    p = np.abs(psi(y - theta[0] - theta[1] * x))
    return p / p.sum(), np.abs(x) * p / np.sum(np.abs(x) * p)


@pytest.mark.parametrize("y6", [1.0, -3.0243, -8.5, -100.0, -1e4])
def test_l2_share_locks_at_one_half_on_both_arms(y6):
    """Once the point is the lone residual of its sign, sum r = 0 forces exactly 1/2."""
    out = fb.run(y=y6)
    x, y = np.array(out["x"]), np.array(out["y"])
    r = y - _line(x, y) @ np.vstack([np.ones_like(x), x])
    assert np.sum(np.sign(r) == np.sign(r[6])) == 1         # the theorem's precondition holds
    assert out["fits"]["l2"]["share_intercept"] == pytest.approx(0.5, abs=1e-12)
    assert out["fits"]["l2"]["share_slope"] == pytest.approx(0.5, abs=1e-12)


def test_l2_share_is_below_one_half_before_the_switch_on():
    out = fb.run(y=6.0)                                      # several residuals share its sign
    assert out["fits"]["l2"]["share_intercept"] < 0.5 - 1e-3


@pytest.mark.parametrize("delta", [1.0, 2.0])
@pytest.mark.parametrize("y6", [-3.0243, -50.0, -1e5])
def test_huber_freezes_at_the_closed_form_offset(delta, y6):
    """Huber fit - inliers-only fit = -delta G^-1 (1, x_k), whatever the outlier's height."""
    out = fb.run(delta=delta, y=y6)
    x, y = np.array(out["x"]), np.array(out["y"])
    m = np.arange(14) != 6
    inl = _line(x[m], y[m])
    A = np.column_stack([np.ones(13), x[m]])
    g = np.linalg.solve(A.T @ A, np.array([1.0, x[6]]))
    fit = np.array([out["fits"]["huber"]["a"], out["fits"]["huber"]["b"]])
    assert fit - inl == pytest.approx(-delta * g, abs=1e-9)


def test_the_closed_form_fails_where_inliers_clip():
    """At delta = 0.5 some inliers leave the quadratic zone: the fit is not the formula."""
    out = fb.run(delta=0.5)
    x, y = np.array(out["x"]), np.array(out["y"])
    m = np.arange(14) != 6
    A = np.column_stack([np.ones(13), x[m]])
    g = np.linalg.solve(A.T @ A, np.array([1.0, x[6]]))
    fit = np.array([out["fits"]["huber"]["a"], out["fits"]["huber"]["b"]])
    assert abs((fit - _line(x[m], y[m]))[0] + 0.5 * g[0]) > 1e-2


@pytest.mark.parametrize("preset", fb.PRESETS)
@pytest.mark.parametrize("name", fb.ESTIMATORS)
def test_slope_over_intercept_share_is_x_k_over_xbar_psi(preset, name):
    out = fb.run(preset, delta=1.0, c=1.0)
    fit = out["fits"][name]
    x, y = np.array(out["x"]), np.array(out["y"])
    k = out["point"]
    psi = {"l2": lambda r: r, "huber": lambda r: np.clip(r, -1.0, 1.0),
           "cauchy": lambda r: r / (1 + r * r)}[name]
    sa, sb = _shares_by_hand(x, y, (fit["a"], fit["b"]), psi)
    assert fit["share_intercept"] == pytest.approx(sa[k], rel=1e-10)
    assert fit["share_slope"] == pytest.approx(sb[k], rel=1e-10)
    p = np.abs(psi(y - fit["a"] - fit["b"] * x))
    xbar = np.sum(np.abs(x) * p) / p.sum()
    assert sb[k] / sa[k] == pytest.approx(abs(x[k]) / xbar, rel=1e-12)
    assert fit["leverage"] == pytest.approx(abs(x[k]) / xbar, rel=1e-10)


def test_mean_weight_on_clean_data_is_one_when_nothing_crosses_delta():
    out = fb.run("reset", delta=1.0)
    x, y = np.array(out["x"]), np.array(out["y"])
    assert np.max(np.abs(y - _line(x, y) @ np.vstack([np.ones_like(x), x]))) < 1.0
    assert out["fits"]["huber"]["mean_weight"] == 1.0


def test_the_outliers_huber_weight_is_delta_over_its_residual():
    fit = fb.run()["fits"]["huber"]
    assert fit["weight"] == pytest.approx(1.0 / abs(fit["residual"]), rel=1e-12)
    assert fit["sum_w"] == pytest.approx(13 + fit["weight"], rel=1e-12)


# --------------------------------------------------------------- controls
def test_the_drag_floor_applies_only_when_asked():
    assert fb.run(y=-30.0, clamp=True)["inputs"]["y"] == fb.DRAG_FLOOR
    assert fb.run(y=-30.0)["inputs"]["y"] == -30.0


def test_which_point_moves():
    out = fb.run("reset", point=2, y=20.0)
    assert out["point"] == 2 and out["y"][2] == 20.0
    assert out["y"][6] == fb.preset_points("reset")[1][6]


def test_drag_is_run_at_every_height():
    ys = [9.0, 1.0, -30.0]
    batch = fb.drag(ys)
    for i, y6 in enumerate(ys):
        frame = fb.run(y=y6)
        for name in fb.ESTIMATORS:
            assert batch[name]["theta"][i] == pytest.approx(
                [frame["fits"][name]["a"], frame["fits"][name]["b"]], abs=1e-12)
            assert batch[name]["share_intercept"][i] == pytest.approx(
                frame["fits"][name]["share_intercept"], abs=1e-12)
            assert batch[name]["residual"][i] == pytest.approx(frame["fits"][name]["residual"],
                                                                abs=1e-12)


@pytest.mark.parametrize("bad", [dict(preset="nope"), dict(cauchy_start="lukewarm"),
                                 dict(delta=0.0), dict(c=-1.0), dict(point=14), dict(point=True),
                                 dict(y=float("nan")), dict(delta=float("inf"))])
def test_bad_controls_are_refused(bad):
    with pytest.raises(ValueError):
        fb.run(**bad)


# ------------------------------------------------------------- the ensembles
def test_clean_draws_are_the_bench_generator():
    Z = fb.clean_draws(4000, seed=11)
    x = fb.preset_points("reset")[0]
    e = Z - (1.0 + 2.0 * x)
    se = fb.NOISE_SIGMA / math.sqrt(e.size)
    assert abs(e.mean()) < 4 * se
    assert abs(e.std() - fb.NOISE_SIGMA) < 4 * fb.NOISE_SIGMA / math.sqrt(2 * e.size)
    assert np.array_equal(Z, fb.clean_draws(4000, seed=11))
    assert not np.array_equal(Z[:5], fb.clean_draws(5, seed=12))
    assert np.array_equal(Z[:5], fb.clean_draws(5, seed=11))          # one draw, row by row


def test_clean_draws_refuses_a_bad_count():
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError):
            fb.clean_draws(bad, seed=1)


def test_ols_batch_is_polyfit():
    Z = fb.clean_draws(3, seed=2)
    x = fb.preset_points("reset")[0]
    assert np.allclose(fb.ols_batch(Z), [_line(x, z) for z in Z], atol=1e-12)


# --------------------------------------------------------- the basin boundary
def test_converged_bisection_is_the_labs_basin_boundary():
    x, y = fb.preset_points()
    H = il.line_design(x)
    ref = il.basin_boundary(H, y, *fb.basin_starts(), 0.2, 1.5, xtol=1e-6)
    assert fb.capped_boundary(sweeps=fb.SWEEPS) == pytest.approx(ref, abs=2e-6)


def test_a_sweep_cap_moves_the_boundary_above_the_fold():
    """Capped solves still sit near a vanished basin: the capped boundary lies above the fold."""
    x, y = fb.preset_points()
    fold = il.basin_fold(il.line_design(x), y, fb.basin_starts()[1], 0.5)[0]
    for cap in (20, 40):
        assert fb.capped_boundary(sweeps=cap, xtol=1e-5) > fold + 5e-3


@pytest.mark.parametrize("c", [0.3, 0.5, 0.534, 0.6])
@pytest.mark.parametrize("sweeps, tol", [(20, 1e-12), (40, 1e-12), (10_000, 1e-6), (10_000, 1e-12)])
def test_a_capped_gap_is_the_labs_basin_gap_with_that_cap(c, sweeps, tol):
    """The model's stored solve at each cap and tolerance: the same gap as the lab's fresh one."""
    x, y = fb.preset_points()
    g = il.basin_gap(il.line_design(x), y, c, *fb.basin_starts(), iters=sweeps, tol=tol)
    ref = g.gap
    assert fb.capped_gap(c, sweeps, tol) == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_basin_pair_is_the_labs_basin_gap():
    x, y = fb.preset_points("outlier_far_end")
    g = il.basin_gap(il.line_design(x), y, 0.6, *fb.basin_starts("outlier_far_end"))
    out = fb.basin_pair(0.6, preset="outlier_far_end")
    get = lambda k: getattr(g, k)
    for key in ("J_a", "J_b", "gap"):
        assert out[key] == pytest.approx(get(key), rel=1e-9)
    assert np.allclose(out["theta_b"], get("theta_b"), atol=1e-9)
    with pytest.raises(ValueError, match="tol must be positive"):
        fb.basin_pair(0.6, tol=0.0)


# ------------------------------------------------------- the browser contract
def test_readouts_are_flat_plain_data_with_the_declared_keys():
    from course.sims.registry import merge_params
    out = fb.readouts()
    assert tuple(out) == fb.READOUTS
    assert all(isinstance(v, (float, str)) for v in out.values())
    assert json.loads(json.dumps(out)) == out
    assert merge_params(fb.PARAMS, {}) == fb.PARAMS


def test_readouts_are_the_frame():
    out = fb.readouts({"preset": "outlier_far_end", "c": 0.5, "set_y": 1, "y": 3.0})
    frame = fb.run("outlier_far_end", c=0.5, y=3.0, clamp=True)
    assert out["huber_share_slope"] == frame["fits"]["huber"]["share_slope"]
    assert out["J_cold"] == frame["basin"]["cold"]["cost"] and out["point"] == 13.0
    assert fb.readouts({"set_y": 1, "y": -50.0})["y"] == fb.DRAG_FLOOR           # the canvas clamps
    assert fb.readouts({"set_y": 1, "y": -50.0, "clamp": 0})["y"] == -50.0       # the console
    with pytest.raises(ValueError):
        fb.readouts({"sigma": 1.0})


@pytest.mark.parametrize("params", [{}, {"preset": "reset"}, {"c": 0.2, "cauchy_start": "cold"},
                                    {"c": 0.5, "cauchy_start": "cold"}])
def test_the_gap_readout_is_the_frames_gap_to_its_resolution(params):
    """Below GAP_RESOLUTION the two costs differ by rounding only: the readout shows 0.
    Above it, the frame's gap itself."""
    p = dict(fb.PARAMS, **params)
    gap = fb.run(p["preset"], c=p["c"], cauchy_start=p["cauchy_start"])["basin"]["gap"]
    shown = fb.readouts(params)["basin_gap"]
    if gap < fb.GAP_RESOLUTION:
        assert shown == 0.0
        # one basin: the two costs agree to a few ulps of a sum of fourteen terms
        out = fb.readouts(params)
        assert abs(out["J_warm"] - out["J_cold"]) <= 64 * np.finfo(float).eps * out["J_warm"]
    else:
        assert shown == gap > fb.GAP_TOL


def test_the_l2_readout_has_weight_one_and_cost_half_the_sum_of_squares():
    out = fb.run()
    x, y = np.array(out["x"]), np.array(out["y"])
    fit = out["fits"]["l2"]
    r = y - fit["a"] - fit["b"] * x
    assert fit["mean_weight"] == 1.0 and fit["sum_w"] == 14.0
    assert fit["cost"] == pytest.approx(0.5 * float(r @ r), rel=1e-12)


def test_a_capped_solve_is_refused_where_convergence_is_promised():
    with pytest.raises(RuntimeError):
        fb.huber_batch(fb.clean_draws(3, seed=1), 0.2, iters=1)
    with pytest.raises(RuntimeError):
        fb.drag([-3.0243], iters=1)


def test_the_fold_needs_a_second_basin_to_follow():
    c_star, theta = fb.fold(0.5)
    assert 0.5 < c_star < 0.6 and theta.shape == (2,)
    with pytest.raises(ValueError):
        fb.fold(0.8)                     # one basin at c = 0.8: nothing to follow
