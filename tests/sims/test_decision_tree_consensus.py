"""The decision tree's robust leaves, measured: what the consensus leaf must do, and does.

The claim each test supports is in its name and docstring.  Errors are
``|theta_hat - theta|`` against the true line the data were drawn from, so
the expected side of every comparison comes from the truth (and, for
convexity, from SciPy's minimiser), never from the model's own output.
200 seeded trials, N = 40, 40 % of the points on a second line (structured
outliers: they agree with each other), sigma = 0.5, as the model's docstring
states.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.optimize import minimize

import irls_lab as il
from course.sims import decision_tree as dt

TRIALS, FRACTION = 200, 0.4
TRUTH = np.array(dt.BENCH_THETA)


@functools.cache
def trials():
    """Per trial: the data and the fits the tree's leaves (old and new) produce."""
    out = []
    for seed in range(TRIALS):
        x, z, wrong = dt.structured_line(seed, fraction=FRACTION)
        H = il.line_design(x)
        start = il.lmeds_line(x, z)
        out.append({
            "x": x, "z": z, "wrong": wrong, "start": start,
            # the old leaf: Huber with scale="mad" from the LS start and from the LMedS start
            "mad_ls": il.irls(H, z, "huber", 1.345).theta,
            "mad_lmeds": il.irls(H, z, "huber", 1.345, theta0=start).theta,
            "robust": dt.fit_line("robust", x, z, dt.BENCH_SIGMA).theta,
            # the other leaf the docstring names: a redescending kernel, scale fixed, from LMedS
            "cauchy": il.irls(H / dt.BENCH_SIGMA, z / dt.BENCH_SIGMA, "cauchy", 2.3849,
                              theta0=start, scale=1.0).theta,
            "consensus": dt.fit_line("consensus", x, z, dt.BENCH_SIGMA),
        })
    return out


def err(theta):
    return float(np.linalg.norm(np.asarray(theta) - TRUTH))


def mean_se(values):
    v = np.asarray(values, dtype=float)
    return v.mean(), v.std(ddof=1) / np.sqrt(v.size)


def huber_cost(theta, Hw, zw):
    return float(il.huber_rho(zw - Hw @ theta, 1.345).sum())


@pytest.mark.parametrize("seed", range(0, TRIALS, 20))
def test_huber_with_a_fixed_scale_has_one_minimum_whatever_the_start(seed):
    """Convexity: SciPy started from least squares and from the LMedS line finds one minimum,
    and it is where the tree's robust leaf (the lab, scale fixed at 1 on whitened rows) lands."""
    t = trials()[seed]
    Hw, zw = il.line_design(t["x"]) / dt.BENCH_SIGMA, t["z"] / dt.BENCH_SIGMA
    ls = np.linalg.lstsq(Hw, zw, rcond=None)[0]
    ends = [minimize(huber_cost, s, args=(Hw, zw), method="BFGS", options={"gtol": 1e-10}).x
            for s in (ls, t["start"])]
    assert np.allclose(ends[0], ends[1], atol=1e-5)
    assert np.allclose(t["robust"], ends[0], atol=1e-5)


def test_huber_from_the_consensus_start_is_worse_than_the_start_itself():
    """The old consensus leaf (Huber, scale="mad", from LMedS) undoes its start: it is worse
    than the LMedS line in every one of the 200 trials (measured: 200 of 200), and agrees with
    Huber from least squares to 1e-6 in at least 90 % of them (measured: 185 of 200)."""
    worse = sum(err(t["mad_lmeds"]) > err(t["start"]) for t in trials())
    same = sum(np.max(np.abs(t["mad_lmeds"] - t["mad_ls"])) < 1e-6 for t in trials())
    assert worse == TRIALS
    assert same >= 0.9 * TRIALS


def test_the_consensus_leaf_beats_huber_and_its_own_start():
    """Refitting on the consensus inliers is what works: its mean error (measured 0.171 +- 0.010)
    is below Huber's with a fixed scale (1.39 +- 0.10) and below the LMedS start's (0.275 +-
    0.015), each by more than 3 SE of the paired difference."""
    for other in ("robust", "start"):
        d = [err(t[other]) - err(t["consensus"].theta) for t in trials()]
        m, se = mean_se(d)
        assert m > 3 * se, (other, m, se)


def test_a_redescending_kernel_from_the_consensus_start_sits_between():
    """Cauchy (c = 2.3849, scale fixed, from LMedS; measured 0.34 +- 0.02) keeps much of what the
    consensus found -- better than Huber -- and the refit is better still (3 paired SE each)."""
    for worse, better in (("robust", "cauchy"), ("cauchy", "consensus")):
        d = [err(t[worse]) - err(getattr(t[better], "theta", t[better])) for t in trials()]
        m, se = mean_se(d)
        assert m > 3 * se, (worse, better, m, se)


def test_the_docstrings_numbers_are_the_benchmarks():
    """The model's docstring table, to the digits it prints (half a unit in the last one)."""
    b = dt.benchmark(TRIALS, FRACTION)
    for got, printed in ((b.start_err, "0.275"), (b.start_se, "0.015"), (b.huber_err, "1.39"),
                         (b.huber_se, "0.10"), (b.refit_err, "0.171"), (b.refit_se, "0.010")):
        half = 0.5 * 10.0 ** -len(printed.split(".")[1])
        assert abs(got - float(printed)) <= half, (got, printed)
    cauchy = mean_se([err(t["cauchy"]) for t in trials()])
    assert abs(cauchy[0] - 0.34) <= 0.005 and abs(cauchy[1] - 0.02) <= 0.005


def test_hubers_error_grows_through_the_threshold_and_the_refits_does_not():
    """The docstring's 0.19, 0.33, 0.58, 1.39 at 10-40 % against the refit's 0.14-0.17: Huber's
    one minimum drifts with the contaminated fraction (each step up by more than 3 SE), while
    the consensus refit stays below 0.2."""
    runs = [dt.benchmark(TRIALS, f) for f in (0.1, 0.2, 0.3, 0.4)]
    for printed, b in zip(("0.19", "0.33", "0.58", "1.39"), runs, strict=True):
        assert abs(b.huber_err - float(printed)) <= 0.005, (b.fraction, b.huber_err)
        assert 0.135 <= b.refit_err < 0.175
    for lo, hi in zip(runs[:-1], runs[1:], strict=True):
        assert hi.huber_err - lo.huber_err > 3 * np.hypot(hi.huber_se, lo.huber_se)


def test_the_consensus_leaf_keeps_the_right_points():
    """Its inlier set is the true line's points: a wrong-line point it keeps lies within 4 sigma
    of the true line (near x = 4.4, where the lines cross and no gate can tell them apart), and
    at least 90 % of the true line's points are kept on average."""
    true_kept = []
    for t in trials():
        inl = t["consensus"].inliers
        on_wrong = np.zeros(inl.size, dtype=bool)
        on_wrong[t["wrong"]] = True
        u_true = (t["z"] - TRUTH[0] - TRUTH[1] * t["x"]) / dt.BENCH_SIGMA
        assert np.all(np.abs(u_true[inl & on_wrong]) < 4.0)
        true_kept.append((inl & ~on_wrong).sum() / (~on_wrong).sum())
    assert np.mean(true_kept) > 0.9


def test_the_benchmark_reports_what_the_trials_measure():
    """dt.benchmark (the numbers the chapter glues) is these trials' mean errors and SEs."""
    b = dt.benchmark(TRIALS, FRACTION)
    for name, key in (("start", "start"), ("huber", "robust"), ("refit", "consensus")):
        m, se = mean_se([err(getattr(t[key], "theta", t[key])) for t in trials()])
        assert np.isclose(getattr(b, f"{name}_err"), m, rtol=1e-12)
        assert np.isclose(getattr(b, f"{name}_se"), se, rtol=1e-12)


def test_fit_line_refuses_an_unknown_family():
    with pytest.raises(ValueError):
        dt.fit_line("gnc", [0.0, 1.0], [0.0, 1.0], 1.0)
