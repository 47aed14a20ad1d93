"""The bench's batched basin sweeps against the per-width loop of the lab's instruments.

``fitting_bench.basin_pairs`` solves the warm and cold Cauchy starts of many
widths in one ``irls_batch`` call, and ``capped_boundaries`` runs several
bisections in lockstep.  The oracle is the plain loop: ``irls_lab.basin_gap``
(two ``irls`` solves) at one width after another, and a bisection written
out here on it.
"""

from __future__ import annotations

import numpy as np
import pytest

import irls_lab as il
from course.sims import fitting_bench as fb


def _loop(preset, c, sweeps, tol):
    """One width the slow way: the lab's basin_gap, and the two solves' sweep counts."""
    x, y = fb.preset_points(preset)
    H = il.line_design(x)
    starts = fb.basin_starts(preset)
    g = il.basin_gap(H, y, c, *starts, iters=sweeps, tol=tol)
    n = [il.irls(H, y, "cauchy", c, theta0=s, scale=1.0, iters=sweeps, tol=tol).sweeps
         for s in starts]
    return g, n


@pytest.mark.parametrize("preset", ["throw_one_outlier", "outlier_far_end"])
def test_basin_pairs_are_the_per_width_loop(preset):
    """Over a grid that crosses the boundary, with per-width caps and tolerances (some solves
    stopped by the cap): the same basins, gaps to 1e-12 and the same sweep counts."""
    cs = np.round(np.concatenate([np.linspace(0.2, 0.5, 7), np.linspace(0.52, 0.62, 6)]), 4)
    caps = np.resize([10_000, 40, 20, 10_000], cs.size)
    tols = np.resize([1e-12, 1e-12, 1e-12, 1e-6], cs.size)
    got = fb.basin_pairs(cs, caps, tols, preset=preset)
    assert len(got) == cs.size
    two = []
    for c, m, t, p in zip(cs, caps, tols, got, strict=True):
        g, n = _loop(preset, float(c), int(m), float(t))
        assert p["theta_a"] == pytest.approx(g.theta_a, abs=1e-12, rel=1e-12), c
        assert p["theta_b"] == pytest.approx(g.theta_b, abs=1e-12, rel=1e-12), c
        for key in ("J_a", "J_b", "gap"):
            assert p[key] == pytest.approx(getattr(g, key), abs=1e-12, rel=1e-12), (c, key)
        assert [p["sweeps_a"], p["sweeps_b"]] == n, c
        assert p["converged"] == g.converged, c
        two.append(p["gap"] > fb.GAP_TOL)
    assert any(two) and not all(two), "the grid should hold one- and two-basin widths"
    assert not all(p["converged"] for p in got), "some solves should stop at their cap"


def test_basin_pairs_keep_solves_and_hand_out_copies():
    """A width asked twice (in one call or two) is the same record; editing a returned
    estimate does not edit the stored one."""
    a, b = fb.basin_pairs([0.45, 0.45])
    assert np.array_equal(a["theta_b"], b["theta_b"])
    a["theta_b"][:] = 0.0
    again = fb.basin_pair(0.45)
    assert np.array_equal(again["theta_b"], b["theta_b"]) and again["theta_b"].any()


def _bisect(sweeps, tol, xtol, lo=0.2, hi=1.5):
    """The lesson's bisection written out on the lab's basin_gap, one width after another."""
    x, y = fb.preset_points()
    H = il.line_design(x)
    starts = fb.basin_starts()
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        two = il.basin_gap(H, y, mid, *starts, iters=sweeps, tol=tol).gap > fb.GAP_TOL
        lo, hi = (mid, hi) if two else (lo, mid)
    return 0.5 * (lo + hi)


def test_lockstep_bisections_are_the_one_at_a_time_loop():
    """Bisections with different caps, tolerances and bracket widths, run together, end
    where each ends alone."""
    runs = [(40, 1e-12, 1e-4), (20, 1e-12, 1e-3), (10_000, 1e-12, 1e-4), (10_000, 1e-6, 1e-3)]
    caps, tols, xtols = zip(*runs, strict=True)
    got = fb.capped_boundaries(caps, tols, xtol=xtols)
    assert got.shape == (len(runs),)
    for run, g in zip(runs, got, strict=True):
        assert g == pytest.approx(_bisect(*run), abs=1e-12), run
    assert fb.capped_boundary(40, xtol=1e-4) == got[0]


def test_widths_and_settings_are_checked():
    with pytest.raises(ValueError, match="1-D"):
        fb.basin_pairs([[0.3, 0.4]])
    with pytest.raises(ValueError, match="sweeps must be integers"):
        fb.basin_pairs([0.3], sweeps=40.0)
    with pytest.raises(ValueError):
        fb.basin_pairs([0.3, 0.4], sweeps=[40, 40, 40])
