"""The Overconfidence Meter: a scalar filter that can be made to lie two ways.

The world is a random walk observed directly::

    x[k+1] = x[k] + w[k],        w[k] ~ N(0, q)          (true process noise)
    z[k]   = x[k] + v[k],        v[k] = rho v[k-1] + sqrt(1 - rho^2) e[k],
                                 e[k] ~ N(0, r)          (Var v = r, lag-1 corr rho)

The filter is the textbook scalar Kalman filter for that model, except for
the two lies the knobs control:

* ``q_ratio``: it believes the process noise is ``q_ratio * q`` (below 1, it
  thinks the world is calmer than it is -- cause 1);
* ``rho``: it believes the measurement errors are white when consecutive
  errors in fact share an AR(1) component (cause 2).

It starts in its own steady state -- covariance ``P0`` and an initial error
drawn from ``N(0, P0)`` -- so at ``q_ratio = 1, rho = 0`` every one of its
innovations is exactly ``N(0, S)`` and the meter reads honest from step one.
The lesson does not say what ``q`` and ``r`` its widget used; this model
fixes ``r = 1`` and ``q = 0.1`` (process noise per step a tenth of the
measurement variance) and Chapter 0 shows how the claims move when that
ratio changes.  The filter itself is
:func:`course.numerics.random_walk.random_walk_filter`.

Inputs and outputs are plain floats and lists, so a browser front end can
drive the same model.  :func:`run` is one draw (what the widget shows);
:func:`ensemble` repeats it over many seeded draws, which is what a claim
about the meter has to be judged on.  :func:`readouts` is :func:`run` with
the portable draw source (:mod:`course.sims.prng`) that the browser's meter
implements too, so the page's numbers can be checked against this model
draw for draw; the chapter's figures and ensembles keep NumPy's generator.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from course.numerics.random_walk import (
    RandomWalkRun,
    random_walk_filter,
    steady_state_posterior,
)
from course.sims.prng import Xoshiro128
from course.sims.registry import merge_params
from course.validate import in_range, positive_float, positive_int
from nis_lab import nis, nis_band_wh, whiteness

Q_TRUE = 0.1    # true process-noise variance per step (state units^2)
R_MEAS = 1.0    # measurement-noise variance (state units^2)

# The browser meter's parameters and their defaults (the lesson's settings).
PARAMS = {"q_ratio": 1.0, "rho": 0.0, "N": 50, "seed": 0}


@dataclass(frozen=True)
class Draw:
    """One run of the meter, in plain data."""
    q_ratio: float
    rho: float
    N: int
    seed: int
    truth: list
    estimate: list
    sigma: list               # posterior standard deviation the filter claims
    innovation: list
    S: list                   # innovation variance the filter claims
    nis: list
    mean_nis: float
    band: tuple               # Wilson-Hilferty 95 % band on mean NIS
    outside_3sigma: float     # fraction of steps with |x - x_hat| > 3 sigma
    rho1: float               # lag-1 autocorrelation of the innovations
    bartlett: float           # 1.96 / sqrt(N)
    verdict: str

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class _Simulation:
    """Truth ``x`` and measurements ``z``, shape (draws, N), and the filter's run on ``z``."""
    x: np.ndarray
    z: np.ndarray
    run: RandomWalkRun


def _simulate(q_ratio, rho, N, draws, rng, q=Q_TRUE, r=R_MEAS) -> _Simulation:
    """Truth, measurements and the filter's run, vectorised over draws: shapes (draws, N).

    The draws are taken in the order a step-by-step simulation takes them
    (the initial error and AR(1) state, then per step the process noise and
    the measurement noise), so the sequence does not depend on how the
    arithmetic is arranged.
    """
    q_ratio = positive_float(q_ratio, "q_ratio")
    rho = in_range(rho, "measurement correlation rho", 0.0, 1.0)
    q, r = positive_float(q, "q"), positive_float(r, "r")
    Qf = q_ratio * q
    P = steady_state_posterior(Qf, r)
    x_hat0 = -rng.standard_normal(draws) * math.sqrt(P)      # error ~ N(0, P): honest start
    v = rng.standard_normal(draws) * math.sqrt(r)            # stationary AR(1) start
    w, e = np.empty((draws, N)), np.empty((draws, N))
    for k in range(N):
        w[:, k] = rng.standard_normal(draws)
        e[:, k] = rng.standard_normal(draws)
    x = np.cumsum(w * math.sqrt(q), axis=1)                  # the random walk, from 0
    vs = np.empty((draws, N))
    drive = math.sqrt(1.0 - rho * rho) * math.sqrt(r)     # AR(1) driving-noise sd
    for k in range(N):
        v = rho * v + drive * e[:, k]
        vs[:, k] = v
    z = x + vs
    # the filter believes Q = q_ratio q and white noise of variance r
    return _Simulation(x=x, z=z, run=random_walk_filter(z, Qf, r, P, x0=x_hat0))


def _statistics(sim: _Simulation):
    """Per draw: NIS values, their mean, the share outside 3 sigma, lag-1 autocorrelation."""
    x, run_ = sim.x, sim.run
    draws, N = x.shape
    S = np.broadcast_to(run_.S, (draws, N)).reshape(-1, 1, 1)
    values = nis(run_.y.reshape(-1, 1), S).reshape(draws, N)     # one batched whitening
    outside = np.mean(np.abs(x - run_.x_hat) > 3.0 * np.sqrt(run_.P), axis=1)
    rho1 = np.array([whiteness(y).rho1 for y in run_.y])
    return values, values.mean(axis=1), outside, rho1


def run(q_ratio: float = 1.0, rho: float = 0.0, N: int = 50, seed: int = 0,
        rng=None) -> Draw:
    """One draw of the meter at the given knob settings.

    ``rng`` is the draw source (anything with ``standard_normal(size)``);
    by default ``numpy.random.default_rng(seed)``.
    """
    N = positive_int(N, "N", minimum=2)
    seed = positive_int(seed, "seed", minimum=0)
    if rng is None:
        rng = np.random.default_rng(seed)
    sim = _simulate(q_ratio, rho, N, 1, rng)
    x, run_ = sim.x, sim.run
    values, mean, outside, rho1 = _statistics(sim)
    mean, outside, rho1 = float(mean[0]), float(outside[0]), float(rho1[0])
    thr = whiteness(run_.y[0]).threshold
    lo, hi = nis_band_wh(N, 1)
    parts = []
    if mean > hi:
        parts.append(f"overconfident by {math.sqrt(mean):.1f}x in sigma")
    elif mean < lo:
        # low NIS is not under-confidence: the error may have moved into the estimate
        parts.append(f"innovations {1 / mean:.1f}x smaller in variance than S claims")
    else:
        parts.append("NIS inside its band")
    parts.append("innovations white" if abs(rho1) < thr else "innovations correlated")
    return Draw(q_ratio=q_ratio, rho=rho, N=N, seed=seed, truth=x[0].tolist(),
                estimate=run_.x_hat[0].tolist(), sigma=np.sqrt(run_.P).tolist(),
                innovation=run_.y[0].tolist(), S=run_.S.tolist(), nis=values[0].tolist(),
                mean_nis=mean, band=(lo, hi), outside_3sigma=outside, rho1=rho1, bartlett=thr,
                verdict="; ".join(parts))


def ensemble(q_ratio: float = 1.0, rho: float = 0.0, N: int = 50,
             draws: int = 4000, seed: int = 2026, q: float = Q_TRUE,
             keep_draws: bool = False) -> dict:
    """The meter's statistics over many independent seeded draws.

    Returns means and Monte-Carlo standard errors of mean NIS, the fraction
    of steps outside 3 sigma and the lag-1 autocorrelation, plus the
    fraction of windows whose mean NIS leaves the band ("convicts"), all as
    plain floats.  With ``keep_draws`` the per-draw statistics are included
    as lists (``draws_mean_nis``, ``draws_outside_3sigma``, ``draws_rho1``).
    """
    N = positive_int(N, "N", minimum=2)
    draws = positive_int(draws, "draws", minimum=2)
    rng = np.random.default_rng(positive_int(seed, "seed", minimum=0))
    _, means, outs, rhos = _statistics(_simulate(q_ratio, rho, N, draws, rng, q=q))
    lo, hi = nis_band_wh(N, 1)
    convict = (means > hi) | (means < lo)

    def stat(a):
        return float(a.mean()), float(a.std(ddof=1) / math.sqrt(a.size)), float(a.std(ddof=1))

    res = {"q_ratio": q_ratio, "rho": rho, "N": N, "draws": draws, "q": q, "r": R_MEAS,
           "band": (lo, hi), "bartlett": float(1.96 / math.sqrt(N))}
    for name, arr in (("mean_nis", means), ("outside_3sigma", outs), ("rho1", rhos)):
        res[name], res[name + "_se"], res[name + "_sd"] = stat(arr)
    p = float(convict.mean())
    res["p_convict"] = p
    res["p_convict_se"] = float(math.sqrt(max(p * (1 - p), 1e-12) / draws))
    res["p_over"] = float((means > hi).mean())
    if keep_draws:
        res["draws_mean_nis"] = means.tolist()
        res["draws_outside_3sigma"] = outs.tolist()
        res["draws_rho1"] = rhos.tolist()
    return res


def readouts(params: dict | None = None) -> dict:
    """What the browser meter shows, drawn from the portable generator.

    Parameters
    ----------
    params : dict, optional
        Any of ``PARAMS`` (``q_ratio`` > 0, ``rho`` in [0, 1), window ``N``
        >= 2, ``seed`` in [0, 2^32)); the rest take their defaults.

    Returns
    -------
    dict
        ``mean_nis``, ``band_lo``, ``band_hi`` (Wilson-Hilferty 95 % band),
        ``nis_state`` (``"inside"``, ``"above"`` or ``"below"`` the band),
        ``outside_3sigma`` (fraction of steps), ``rho1`` and ``bartlett``
        (lag-1 autocorrelation of the innovations and 1.96/sqrt(N)),
        ``white`` (``"white"`` or ``"correlated"``) and ``verdict`` (the
        sentence :func:`run` writes).

    Examples
    --------
    >>> r = readouts({"q_ratio": 1.0, "N": 50})
    >>> r["band_hi"] > 1.0 > r["band_lo"]
    True
    """
    p = merge_params(PARAMS, params)
    if p["N"] < 2:
        raise ValueError(f"window N must be at least 2; got {p['N']}")
    d = run(p["q_ratio"], p["rho"], p["N"], p["seed"], rng=Xoshiro128(p["seed"]))
    lo, hi = d.band
    return {
        "mean_nis": d.mean_nis, "band_lo": lo, "band_hi": hi,
        "nis_state": "above" if d.mean_nis > hi else "below" if d.mean_nis < lo else "inside",
        "outside_3sigma": d.outside_3sigma, "rho1": d.rho1, "bartlett": d.bartlett,
        "white": "white" if abs(d.rho1) < d.bartlett else "correlated",
        "verdict": d.verdict,
    }
