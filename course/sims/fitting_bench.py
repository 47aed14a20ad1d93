"""The Robust Fitting Bench: fourteen points, three estimators, one point you move.

The model behind Chapter 4.  A set of points near the line ``y = 1 + 2x`` is
fitted three ways at once -- least squares (L2), Huber with threshold
``delta`` and Cauchy with width ``c`` -- and the bench reads off, for the
point you are moving, how hard it pulls on each fit.  The solves are chained
as the lesson's bench chains them: the L2 fit seeds Huber, and the Huber fit
seeds Cauchy (the *warm* start).  The *cold* Cauchy start is the exact line
through the moved point and its neighbour, the worst start a contaminated
two-point sample can hand you; the basin readout solves from both starts
every time, whichever one the displayed Cauchy line uses.

Every estimate comes from :mod:`irls_lab`, the course's one implementation
of kernels, IRLS and the instruments; this module only says which data and
which solve settings the bench uses, and arranges the readouts.

The bench's settings (the lesson's, where it states them):

* residuals are *not* whitened: ``delta`` and ``c`` act on raw residuals
  (scale 1), and the points scatter with sigma ``NOISE_SIGMA`` = 0.35, so the
  default ``delta = 1`` is about 2.9 sigma;
* every solve runs to convergence (``SWEEPS``, ``TOL``); pass ``iters=40`` to
  reproduce the lesson's 40-sweep cap;
* a dragged point cannot go below ``DRAG_FLOOR`` (the canvas clamps it;
  the lesson's console can set any value, ``clamp=False`` here);
* the presets: ``"reset"`` (the clean points), ``"throw_one_outlier"``
  (point 6 pulled down by 13.0: the lab's published points) and
  ``"outlier_far_end"`` (point 13, at the largest x, pulled down by
  ``FAR_END_PULL`` = 15.0 from its clean value -- a construction the
  lesson does not list; Chapter 4 derives it from the lesson's own table).

Inputs are plain numbers and strings; :func:`run` returns a dict of floats,
ints, bools, strings and lists (JSON-serialisable, keys stable), which is
what the browser version of the bench will consume.
"""

from __future__ import annotations

import functools
import math

import numpy as np

import irls_lab as il

PRESETS = ("reset", "throw_one_outlier", "outlier_far_end")
STARTS = ("warm", "cold")
ESTIMATORS = ("l2", "huber", "cauchy")

NOISE_SIGMA = 0.35            # sigma of the bench's clean scatter (Chapter 4, Experiment 5)
TRUE_LINE = (1.0, 2.0)        # the points scatter about y = 1 + 2x
DRAG_FLOOR = -8.5             # the canvas clamps a drag at y_lo + 0.5 with y_lo = -9
MID_POINT = il.BENCH_OUTLIER  # index 6, x = 4.6154
FAR_END_POINT = 13            # x = 10, the largest abscissa
FAR_END_PULL = 15.0           # inferred from the lesson's far-end table (see Chapter 4)
GAP_TOL = 1e-3                # basin gap above which the readout turns red
# The browser readout's resolution on the basin gap: two starts that end in one basin give
# two costs that differ only by rounding in their sums of fourteen terms (a few ulps, a
# relative 1e-16 .. 1e-14, and different bits in every libm), so a smaller gap is shown as 0.
GAP_RESOLUTION = 1e-12
SWEEPS, TOL = 10_000, 1e-12   # converged solves


def preset_points(preset: str = "throw_one_outlier") -> tuple[np.ndarray, np.ndarray]:
    """The abscissae and heights of one preset.

    Parameters
    ----------
    preset : {"reset", "throw_one_outlier", "outlier_far_end"}

    Returns
    -------
    x, y : ndarray, shape (14,), float64
        Fresh arrays (the caller may edit them).

    Examples
    --------
    >>> x, y = preset_points("outlier_far_end")
    >>> round(float(y[FAR_END_POINT]), 4), round(float(y[MID_POINT]), 4)
    (6.0286, 9.9757)
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {PRESETS}; got {preset!r}")
    if preset == "throw_one_outlier":
        return il.bench_points(clean=False)
    x, y = il.bench_points(clean=True)
    if preset == "outlier_far_end":
        y[FAR_END_POINT] -= FAR_END_PULL
    return x, y


def marked_point(preset: str) -> int:
    """The point a preset marks (the one its bars and its cold start refer to)."""
    return FAR_END_POINT if preset == "outlier_far_end" else MID_POINT


def neighbour(k: int, n: int) -> int:
    """The neighbour the cold start pairs with point ``k``: the next one, or the
    previous one for the last point."""
    return k + 1 if k + 1 < n else k - 1


def solve(H, y, kernel: str, tune: float, theta0=None, iters: int = SWEEPS,
          tol: float = TOL) -> il.IRLSResult:
    """One ``irls_lab.irls`` solve with the bench's settings: raw residuals (scale 1),
    run to convergence.  Returns the lab's ``IRLSResult``."""
    return il.irls(H, y, kernel, tune, theta0=theta0, scale=1.0, iters=iters, tol=tol)


def solve_batch(H, Z, kernel: str, tune: float, theta0=None, iters: int = SWEEPS,
                tol: float = TOL) -> il.IRLSBatch:
    """``irls_lab.irls_batch`` with the bench's settings: B data sets (or B starts) at once."""
    return il.irls_batch(H, Z, kernel, tune, theta0=theta0, scale=1.0, iters=iters, tol=tol)


def _readout(H, y, k, theta, kernel, tune, w, sweeps, converged) -> dict:
    """What the bench prints for one estimator's fit."""
    x = H[:, 1]
    r = y - H @ theta
    psi_all = np.asarray(_psi(kernel)(r, tune), dtype=float)
    S = il.shares(H, y, theta, kernel, tune)
    sum_psi = float(np.abs(psi_all).sum())
    sum_xpsi = float(np.abs(x * psi_all).sum())
    xbar = sum_xpsi / sum_psi
    return {
        "a": float(theta[0]), "b": float(theta[1]),
        "residual": float(r[k]), "psi": float(psi_all[k]), "weight": float(w[k]),
        "share_intercept": float(S[k, 0]), "share_slope": float(S[k, 1]),
        "sum_abs_psi": sum_psi, "sum_abs_x_psi": sum_xpsi, "xbar_psi": xbar,
        "leverage": float(abs(x[k]) / xbar),
        "sum_w": float(np.sum(w)), "mean_weight": float(np.mean(w)),
        "cost": il.robust_cost(H, y, theta, kernel, tune),
        "sweeps": int(sweeps), "converged": bool(converged),
    }


def _psi(kernel):
    return {"l2": lambda r, t: np.asarray(r, dtype=float),
            "huber": il.huber_psi, "cauchy": il.cauchy_psi}[kernel]


def run(preset: str = "throw_one_outlier", delta: float = 1.0, c: float = 1.0,
        point: int | None = None, y: float | None = None, cauchy_start: str = "warm",
        clamp: bool = False, iters: int = SWEEPS, tol: float = TOL) -> dict:
    """One frame of the bench: the three fits and every readout under the canvas.

    Parameters
    ----------
    preset : {"reset", "throw_one_outlier", "outlier_far_end"}
        The data before any drag.
    delta : float
        Huber threshold, data units (> 0).
    c : float
        Cauchy width, data units (> 0).
    point : int, optional
        The point being moved (its bars, its cold start); default: the
        preset's marked point.
    y : float, optional
        New height of that point, data units; default: leave it.
    cauchy_start : {"warm", "cold"}
        Which solve the displayed Cauchy fit is: from the Huber fit (warm) or
        from the line through the point and its neighbour (cold).  The basin
        readout always has both.
    clamp : bool
        Apply the canvas's drag floor (``y >= DRAG_FLOOR``).
    iters, tol : int, float
        IRLS sweep cap and step tolerance of every robust solve.

    Returns
    -------
    dict
        ``inputs`` (the normalised controls), ``x``, ``y`` (lists of 14
        floats), ``point`` (int), ``fits`` (``"l2"``, ``"huber"``,
        ``"cauchy"`` -> :func:`estimator readouts <_readout>`: ``a``, ``b``,
        ``residual``, ``psi``, ``weight``, ``share_intercept``,
        ``share_slope``, ``sum_abs_psi``, ``sum_abs_x_psi``, ``xbar_psi``,
        ``leverage``, ``sum_w``, ``mean_weight``, ``cost``, ``sweeps``,
        ``converged``; the L2 weight is 1 and its cost ``sum r^2 / 2``),
        ``basin`` (``c``, ``start_line`` {a, b}, ``warm`` and ``cold``
        {a, b, cost, sweeps, converged}, ``gap``, ``two_basins``,
        ``gap_tol``).

    Examples
    --------
    >>> out = run()
    >>> round(out["fits"]["l2"]["share_intercept"], 4), round(out["fits"]["huber"]["a"], 4)
    (0.5, 1.0642)
    """
    if cauchy_start not in STARTS:
        raise ValueError(f"cauchy_start must be one of {STARTS}; got {cauchy_start!r}")
    delta = float(delta)
    c = float(c)
    if not (math.isfinite(delta) and delta > 0 and math.isfinite(c) and c > 0):
        raise ValueError("delta and c must be positive and finite")
    x, ys = preset_points(preset)
    n = x.size
    k = marked_point(preset) if point is None else point
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
        raise ValueError(f"point must be an integer index in [0, {n}); got {point!r}")
    k = int(k)
    if y is not None:
        yk = float(y)
        if not math.isfinite(yk):
            raise ValueError(f"y must be finite; got {y!r}")
        ys[k] = max(yk, DRAG_FLOOR) if clamp else yk
    H = il.line_design(x)
    ones = np.ones(n)
    th_l2 = il.weighted_lstsq(H, ys, ones)
    hub = solve(H, ys, "huber", delta, th_l2, iters, tol)
    warm = solve(H, ys, "cauchy", c, hub.theta, iters, tol)
    line = il.two_point_line(x, ys, k, neighbour(k, n))
    cold = solve(H, ys, "cauchy", c, line, iters, tol)
    shown = warm if cauchy_start == "warm" else cold
    fits = {
        "l2": _readout(H, ys, k, th_l2, "l2", 1.0, ones, 1, True),
        "huber": _readout(H, ys, k, hub.theta, "huber", delta, hub.w, hub.sweeps, hub.converged),
        "cauchy": _readout(H, ys, k, shown.theta, "cauchy", c, shown.w, shown.sweeps,
                           shown.converged),
    }
    J = {}
    for name, res in (("warm", warm), ("cold", cold)):
        J[name] = {"a": float(res.theta[0]), "b": float(res.theta[1]),
                   "cost": il.robust_cost(H, ys, res.theta, "cauchy", c),
                   "sweeps": int(res.sweeps), "converged": bool(res.converged)}
    gap = abs(J["warm"]["cost"] - J["cold"]["cost"]) / min(J["warm"]["cost"], J["cold"]["cost"])
    return {
        "inputs": {"preset": preset, "delta": delta, "c": c, "point": k,
                   "y": float(ys[k]), "cauchy_start": cauchy_start, "clamp": bool(clamp),
                   "iters": int(iters), "tol": float(tol)},
        "x": x.tolist(), "y": ys.tolist(), "point": k,
        "fits": fits,
        "basin": {"c": c, "start_line": {"a": float(line[0]), "b": float(line[1])},
                  "warm": J["warm"], "cold": J["cold"], "gap": float(gap),
                  "two_basins": bool(gap > GAP_TOL), "gap_tol": GAP_TOL},
    }


def drag(ys, preset: str = "throw_one_outlier", point: int | None = None, delta: float = 1.0,
         c: float = 1.0, iters: int = SWEEPS, tol: float = TOL) -> dict:
    """The three warm-chained fits with one point moved to each height in ``ys``.

    The batched form of dragging the point: one L2, Huber and Cauchy solve per
    height, the Huber fits started from the L2 fits and the Cauchy fits from
    the Huber fits, exactly as :func:`run` chains them.

    Parameters
    ----------
    ys : array_like, shape (B,), float64
        Heights of the moved point, data units.
    preset, point, delta, c, iters, tol
        As for :func:`run`.

    Returns
    -------
    dict
        ``y`` (B,) and, per estimator ``"l2"``, ``"huber"``, ``"cauchy"``, a
        dict of arrays: ``theta`` (B, 2), ``residual`` (B,), the moved
        point's residual, ``share_intercept`` and ``share_slope`` (B,).

    Raises
    ------
    RuntimeError
        If a robust solve stops at the sweep cap.

    Examples
    --------
    >>> out = drag([-3.0243, -1000.0])
    >>> out["l2"]["share_intercept"].round(4), out["huber"]["share_intercept"].round(4)
    (array([0.5, 0.5]), array([0.1876, 0.1876]))
    """
    x, y0 = preset_points(preset)
    k = marked_point(preset) if point is None else int(point)
    ys = np.asarray(ys, dtype=float)
    Z = np.repeat(y0[None, :], ys.size, axis=0)
    Z[:, k] = ys
    H = il.line_design(x)
    th_l2 = ols_batch(Z, x)
    hub = solve_batch(H, Z, "huber", delta, th_l2, iters, tol)
    cau = solve_batch(H, Z, "cauchy", c, hub.theta, iters, tol)
    th_h, th_c = hub.theta, cau.theta
    if not (np.all(hub.converged) and np.all(cau.converged)):
        raise RuntimeError(f"a robust solve did not converge in {iters} sweeps")
    out = {"y": ys}
    for name, th, tune in (("l2", th_l2, 1.0), ("huber", th_h, delta), ("cauchy", th_c, c)):
        S = np.array([il.shares(H, z, t, name, tune)[k] for z, t in zip(Z, th, strict=True)])
        out[name] = {"theta": th, "residual": ys - H[k] @ th.T,
                     "share_intercept": S[:, 0], "share_slope": S[:, 1]}
    return out


# The browser contract of course.sims.registry: flat parameters with typed defaults, and
# readouts of floats and strings.  ``point = -1`` means the preset's marked point, and the
# point keeps its preset height unless ``set_y`` is 1.
PARAMS = {"preset": "throw_one_outlier", "delta": 1.0, "c": 1.0, "point": -1, "y": 0.0,
          "set_y": 0, "cauchy_start": "warm", "clamp": 1}
READOUTS = tuple(f"{e}_{k}" for e in ESTIMATORS
                 for k in ("a", "b", "residual", "psi", "share_intercept", "share_slope",
                           "mean_weight", "cost")) + (
    "point", "y", "J_warm", "J_cold", "basin_gap", "basins")


def readouts(params: dict | None = None) -> dict:
    """What the browser bench shows for one frame, one flat key per number.

    Parameters
    ----------
    params : dict, optional
        Any of ``PARAMS``; the rest take their defaults.  ``clamp`` defaults to
        1 because the canvas clamps a drag (the console does not).

    Returns
    -------
    dict
        For each estimator ``e`` in ``ESTIMATORS``: ``e_a``, ``e_b`` (the fit),
        ``e_residual`` and ``e_psi`` (the moved point's), ``e_share_intercept``
        and ``e_share_slope`` (both arms), ``e_mean_weight``, ``e_cost``; and
        ``point``, ``y`` (the moved point, after any clamp), ``J_warm``,
        ``J_cold``, ``basin_gap`` (:func:`run`'s gap, or 0.0 where it is below
        ``GAP_RESOLUTION``: rounding, not a measurement) and ``basins``
        (``"one"`` or ``"two"``).  The keys are ``READOUTS``.

    Examples
    --------
    >>> out = readouts({"c": 0.2, "cauchy_start": "cold"})
    >>> out["basins"], round(out["cauchy_b"], 3), round(out["l2_share_intercept"], 4)
    ('two', 18.573, 0.5)
    """
    from course.sims.registry import merge_params

    p = merge_params(PARAMS, params)
    frame = run(p["preset"], delta=p["delta"], c=p["c"],
                point=None if p["point"] < 0 else p["point"],
                y=p["y"] if p["set_y"] else None, cauchy_start=p["cauchy_start"],
                clamp=bool(p["clamp"]))
    out = {f"{e}_{k}": frame["fits"][e][k] for e in ESTIMATORS
           for k in ("a", "b", "residual", "psi", "share_intercept", "share_slope",
                     "mean_weight", "cost")}
    b = frame["basin"]
    out.update(point=float(frame["point"]), y=frame["inputs"]["y"], J_warm=b["warm"]["cost"],
               J_cold=b["cold"]["cost"],
               basin_gap=b["gap"] if b["gap"] >= GAP_RESOLUTION else 0.0,
               basins="two" if b["two_basins"] else "one")
    return out


def clean_draws(draws: int, seed: int) -> np.ndarray:
    """Fresh clean data sets from the bench's generator, one per row.

    Each row is fourteen heights ``1 + 2 x_i + NOISE_SIGMA * e_i`` at the
    bench's abscissae, ``e_i`` standard normal from
    ``np.random.default_rng(seed)`` (one ``(draws, 14)`` draw, row by row).

    Parameters
    ----------
    draws : int
        Number of data sets (> 0).
    seed : int
        Seed of the generator.

    Returns
    -------
    Z : ndarray, shape (draws, 14), float64

    Examples
    --------
    >>> clean_draws(3, seed=1).shape
    (3, 14)
    """
    if isinstance(draws, bool) or int(draws) != draws or draws < 1:
        raise ValueError(f"draws must be a positive integer; got {draws!r}")
    x, _ = il.bench_points(clean=True)
    a, b = TRUE_LINE
    rng = np.random.default_rng(seed)
    return a + b * x + NOISE_SIGMA * rng.standard_normal((int(draws), x.size))


def huber_batch(Z: np.ndarray, delta: float, iters: int = SWEEPS, tol: float = TOL) -> dict:
    """Huber fits (raw residuals, least-squares start) of every row of ``Z``.

    Parameters
    ----------
    Z : array_like, shape (B, 14), float64
        Data sets at the bench's abscissae (e.g. :func:`clean_draws`).
    delta : float
        Huber threshold, data units.
    iters, tol : int, float
        Sweep cap and step tolerance.

    Returns
    -------
    dict
        ``theta`` (B, 2), ``w`` (B, 14), ``mean_weight`` (B,), ``sweeps``
        (B,), ``converged`` (B,) -- NumPy arrays.

    Raises
    ------
    RuntimeError
        If any fit stops at the sweep cap.
    """
    Z = np.asarray(Z, dtype=float)
    x, _ = il.bench_points(clean=True)
    out = solve_batch(il.line_design(x), Z, "huber", delta, None, iters, tol)
    theta, w, sweeps, conv = out.theta, out.w, out.sweeps, out.converged
    if not np.all(conv):
        raise RuntimeError(f"{int(np.sum(~conv))} Huber fits did not converge in {iters} sweeps")
    return {"theta": theta, "w": w, "mean_weight": w.mean(axis=1), "sweeps": sweeps,
            "converged": conv}


def clean_fits(delta: float, draws: int, seed: int) -> dict:
    """Huber fits of the bench's clean draws ``clean_draws(draws, seed)``, kept for reuse.

    The chapter's ensembles and the drills' ask for the same seeded draws at the
    same thresholds; each ``(delta, draws, seed)`` is fitted once per process.
    Row ``b`` is the same fit whatever ``draws`` is (``irls_batch`` reduces row
    by row), so the first rows of a large ensemble are a smaller one.

    Returns
    -------
    dict
        ``theta`` (draws, 2), ``w`` (draws, 14), ``mean_weight`` (draws,):
        fresh copies.

    Examples
    --------
    >>> a, b = clean_fits(0.35, 50, 7), clean_fits(0.35, 20, 7)
    >>> bool(np.array_equal(a["theta"][:20], b["theta"]))
    True
    """
    out = _clean_fits(float(delta), int(draws), int(seed))
    return {k: v.copy() for k, v in out.items()}


@functools.lru_cache(maxsize=32)
def _clean_fits(delta, draws, seed):
    return huber_batch(clean_draws(draws, seed), delta)


def ols_batch(Z: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """Least-squares fits of every row of ``Z``, shape (B, 2): one ``irls_batch`` sweep of
    the L2 kernel (weight 1), at the bench's abscissae unless ``x`` is given."""
    x = preset_points("reset")[0] if x is None else np.asarray(x, dtype=float)
    return solve_batch(il.line_design(x), np.asarray(Z, dtype=float), "l2", 1.0, iters=1).theta


def basin_starts(preset: str = "throw_one_outlier") -> tuple[np.ndarray, np.ndarray]:
    """The two starts of the bench's basin check on a preset: the Huber fit
    (``delta = 1``, converged) and the line through the marked point and its
    neighbour.  Fresh arrays on every call."""
    huber, cold = _basin_starts(preset)
    return huber.copy(), cold.copy()


@functools.cache
def _basin_starts(preset):
    x, y = preset_points(preset)
    H = il.line_design(x)
    k = marked_point(preset)
    huber = solve(H, y, "huber", 1.0).theta
    return huber, il.two_point_line(x, y, k, neighbour(k, x.size))


# (preset, c, sweeps, tol) -> basin pair: each is solved once per process, so the chapter's
# tables, bisections and figures share their solves
_PAIRS: dict[tuple[str, float, int, float], dict] = {}
_PAIRS_MAX = 8192


def _settings(cs, sweeps, tol) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Widths, sweep caps and tolerances as three (M,) arrays (scalars broadcast)."""
    cs = np.asarray(cs, dtype=float)
    if cs.ndim != 1:
        raise ValueError(f"cs must be a scalar or a 1-D array of widths; got shape {cs.shape}")
    caps = np.asarray(sweeps)
    if not np.issubdtype(caps.dtype, np.integer):
        raise ValueError(f"sweeps must be integers; got {sweeps!r}")
    caps, tols = (np.broadcast_to(a, cs.shape) for a in (caps.astype(np.int64),
                                                         np.asarray(tol, dtype=float)))
    return cs, caps, tols


def basin_pairs(cs, sweeps=SWEEPS, tol=TOL, preset: str = "throw_one_outlier") -> list[dict]:
    """:func:`basin_pair` at every width in ``cs``, the missing solves in one batch.

    The warm and the cold Cauchy solve of every width not solved before in
    this process go to one ``irls_lab.irls_batch`` call (a width per fit,
    and a sweep cap and tolerance per fit), so a sweep over ``c`` costs about
    as many IRLS sweeps as its slowest solve, not as all of them together.

    Parameters
    ----------
    cs : array_like, shape (M,), float64
        Cauchy widths, data units (> 0).
    sweeps : int or array_like of int, shape (M,)
        IRLS sweep cap of both solves at each width.
    tol : float or array_like, shape (M,), float64
        Step tolerance of both solves at each width.
    preset : str
        Which data (see :func:`preset_points`).

    Returns
    -------
    list of dict
        One :func:`basin_pair` record per width, in the order of ``cs``.

    Examples
    --------
    >>> [round(p["gap"], 2) for p in basin_pairs([0.2, 0.5, 0.6])]
    [4.42, 5.85, 0.0]
    """
    cs, caps, tols = _settings(cs, sweeps, tol)
    keys = [(preset, float(c), int(m), float(t)) for c, m, t in zip(cs, caps, tols, strict=True)]
    todo = list(dict.fromkeys(k for k in keys if k not in _PAIRS))
    if todo:
        if len(_PAIRS) + len(todo) > _PAIRS_MAX:
            _PAIRS.clear()
        x, y = preset_points(preset)
        H = il.line_design(x)
        starts = np.vstack(_basin_starts(preset))                  # warm, cold
        n = len(todo)
        two = lambda i: np.repeat([k[i] for k in todo], 2)           # noqa: E731
        out = il.irls_batch(H, np.broadcast_to(y, (2 * n, y.size)), "cauchy", two(1),
                            theta0=np.tile(starts, (n, 1)), scale=1.0, iters=two(2),
                            tol=two(3))
        for i, key in enumerate(todo):
            a, b = 2 * i, 2 * i + 1
            J = [il.robust_cost(H, y, out.theta[j], "cauchy", key[1]) for j in (a, b)]
            _PAIRS[key] = {"theta_a": out.theta[a], "theta_b": out.theta[b], "J_a": J[0],
                           "J_b": J[1], "gap": abs(J[0] - J[1]) / min(J),
                           "sweeps_a": int(out.sweeps[a]), "sweeps_b": int(out.sweeps[b]),
                           "converged": bool(out.converged[a] and out.converged[b])}
    return [{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in _PAIRS[key].items()}
            for key in keys]


def basin_pair(c: float, sweeps: int = SWEEPS, tol: float = TOL,
               preset: str = "throw_one_outlier") -> dict:
    """The bench's two Cauchy solves at width ``c`` (warm and cold start), as
    ``irls_lab.basin_gap`` returns them with ``iters=sweeps, tol=tol``.

    One width of :func:`basin_pairs`: solved once per process and kept, so a
    table, a bisection and a figure share their solves.

    Returns
    -------
    dict
        ``theta_a``, ``theta_b`` (ndarray (2,): warm, cold), ``J_a``, ``J_b``
        (their Cauchy costs), ``gap`` (``|J_a - J_b| / min``), ``sweeps_a``,
        ``sweeps_b`` (IRLS sweeps of each solve) and ``converged`` (both
        stopped on the step tolerance).

    Examples
    --------
    >>> out = basin_pair(0.2)
    >>> round(out["J_a"], 4), round(out["J_b"], 4), out["theta_b"].round(3)
    (0.4794, 2.5997, array([-88.706,  18.573]))
    """
    return basin_pairs([c], sweeps, tol, preset)[0]


def capped_gap(c: float, sweeps: int = 40, tol: float = TOL,
               preset: str = "throw_one_outlier") -> float:
    """The two-start basin gap at ``c`` when every Cauchy solve stops after ``sweeps``
    sweeps or when its step falls below ``tol`` (:func:`basin_pair`'s ``gap``).

    Examples
    --------
    >>> round(capped_gap(0.534, sweeps=40), 2), capped_gap(0.534, sweeps=10_000) < 1e-12
    (5.98, True)
    """
    return basin_pair(c, sweeps, tol, preset)["gap"]


def capped_boundaries(sweeps, tol=TOL, lo: float = 0.2, hi: float = 1.5, gap: float = GAP_TOL,
                      xtol=1e-6, preset: str = "throw_one_outlier") -> np.ndarray:
    """:func:`capped_boundary` for several solver settings at once.

    The bisections run in lockstep: at every step the midpoints of all the
    brackets still wider than their ``xtol`` are solved in one batch
    (:func:`basin_pairs`), and each bracket is halved exactly as
    :func:`capped_boundary` halves it alone.

    Parameters
    ----------
    sweeps : int or array_like of int, shape (K,)
        Sweep cap of each bisection's solves.
    tol, xtol : float or array_like, shape (K,)
        Step tolerance of each bisection's solves, and its final bracket width.
    lo, hi, gap, preset
        As for :func:`capped_boundary`, shared by all.

    Returns
    -------
    ndarray, shape (K,), float64
        The midpoint of each final bracket.

    Examples
    --------
    >>> capped_boundaries([40, SWEEPS], xtol=[1e-6, 1e-5]).round(4)
    array([0.5364, 0.5282])
    """
    caps, tols, xtols = np.broadcast_arrays(np.atleast_1d(sweeps), np.asarray(tol, dtype=float),
                                            np.asarray(xtol, dtype=float))
    lo_ = np.full(caps.shape, float(lo))
    hi_ = np.full(caps.shape, float(hi))
    while np.any(live := hi_ - lo_ > xtols):
        mid = 0.5 * (lo_[live] + hi_[live])
        two = np.array([p["gap"] > gap for p in basin_pairs(mid, caps[live], tols[live], preset)])
        lo_[live] = np.where(two, mid, lo_[live])
        hi_[live] = np.where(two, hi_[live], mid)
    return 0.5 * (lo_ + hi_)


def capped_boundary(sweeps: int = 40, tol: float = TOL, lo: float = 0.2, hi: float = 1.5,
                    gap: float = GAP_TOL, xtol: float = 1e-6,
                    preset: str = "throw_one_outlier") -> float:
    """The lesson's basin-boundary procedure, with its solver settings exposed.

    Bisect on ``c`` in ``[lo, hi]`` for the width below which the two starts of
    :func:`basin_starts` end more than ``gap`` apart in relative cost
    (:func:`capped_gap`), every Cauchy solve stopped after ``sweeps`` sweeps or
    when its step falls below ``tol``.  ``irls_lab.basin_boundary`` refuses an
    unconverged solve (its gap is not trustworthy), so the capped procedure is
    spelled out here: it is how the lesson's 0.5364 arises.

    Parameters
    ----------
    sweeps : int
        IRLS sweep cap of every solve (the lesson's bench: 40).
    tol : float
        Step tolerance of every solve.
    lo, hi : float
        Bracket on ``c`` (two basins at ``lo``, one at ``hi``).
    gap : float
        Relative cost gap that counts as two basins.
    xtol : float
        Width of the final bracket.
    preset : str
        Which data (see :func:`preset_points`).

    Returns
    -------
    float
        Midpoint of the final bracket.

    Examples
    --------
    >>> round(capped_boundary(40), 4)
    0.5364
    """
    return float(capped_boundaries(sweeps, tol, lo, hi, gap, xtol, preset)[0])


def fold(c_seed: float = 0.5, preset: str = "throw_one_outlier") -> tuple[float, np.ndarray]:
    """Where the cold start's basin of the Cauchy cost ends: ``irls_lab.basin_fold`` from
    the cold start, seeded at ``c_seed`` (where the two starts must still find two basins).

    Returns
    -------
    c_star : float
        The width at which the basin's minimum meets a saddle.
    theta_star : ndarray, shape (2,)
        The line at which they meet.

    Examples
    --------
    >>> round(fold()[0], 4)
    0.5283
    """
    c_star, theta = _fold(float(c_seed), preset)
    return c_star, theta.copy()


@functools.cache
def _fold(c_seed, preset):
    if not basin_pair(c_seed, preset=preset)["gap"] > GAP_TOL:
        raise ValueError(f"no second basin at c = {c_seed}: cannot seed the search")
    x, y = preset_points(preset)
    return il.basin_fold(il.line_design(x), y, _basin_starts(preset)[1], c_seed)
