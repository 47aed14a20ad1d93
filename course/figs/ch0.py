"""Chapter 0 figures: the lying filter, whitening, bands, the meter, the clearance."""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import norm

from course import plots
from course.book.figures import register
from course.numerics.random_walk import random_walk_filter
from course.sims import overconfidence as meter
from nis_lab import nis_band, nis_band_wh, whiten

# The settings the lesson's "what to notice" list walks through.
METER_SETTINGS = [
    ("honest", 1.0, 0.0),
    ("cause 1: Q ratio 0.06", 0.06, 0.0),
    ("cause 2: rho 0.9", 1.0, 0.9),
    ("the middle: rho 0.5", 1.0, 0.5),
]
DEFAULT_DRAW = 0


def lying_filter_run():
    """The opening scenario's data: truth, the filter's estimate and its reported sigma (m).

    The filter is the meter's (a random walk observed directly,
    :func:`course.numerics.random_walk.random_walk_filter`), tuned for calm
    motion: a process noise of 1.6e-7 m^2 a step against a 1 m measurement
    sigma, so its own steady-state sigma is 2 cm and its gain about 4e-4.  The
    truth does not move calmly: a slip carries it 42 cm sideways over the
    first twenty seconds (then it holds), plus a small random walk.  The filter
    follows with a time constant of minutes, so the error walks out to about
    40 cm and stays there while the reported sigma sits at 2 cm.

    Returns
    -------
    dict
        ``t`` (s), ``x``, ``x_hat``, ``sigma`` (m), arrays of shape (600,).
    """
    rng = np.random.default_rng(11)
    K, dt = 600, 0.1
    q_model, r = 1.6e-7, 1.0                # m^2 per step (what the filter assumes), m^2
    t = np.arange(K) * dt
    noise = rng.standard_normal((K, 2))     # per step: truth's random walk, measurement noise
    x = 0.42 * (1.0 - np.exp(-t / 6.0)) + np.cumsum(noise[:, 0] * 1e-3)
    z = x + noise[:, 1] * math.sqrt(r)
    run = random_walk_filter(z, q_model, r, P0=4.0e-4, x0=0.0)
    return {"t": t, "x": x, "x_hat": run.x_hat, "sigma": np.sqrt(run.P)}


@register("ch0-lying-filter")
def lying_filter():
    """The opening plot: a 2 cm claim against an error that walks to 40 cm and stays."""
    d = lying_filter_run()
    t, err, sig = d["t"], 100 * np.abs(d["x"] - d["x_hat"]), 100 * d["sigma"]     # cm
    fig, ax = plots.new_figure(width=7.0, height=2.6)
    ax.fill_between(t, 0, sig, color=plots.CLAIM, alpha=0.35, lw=0, label="reported 1σ")
    ax.plot(t, err, color=plots.TRUTH, label="|actual error| (survey truth)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cm")
    ax.set_ylim(0, 50)
    ax.set_title("What the filter claims, and what happened")
    ax.legend(loc="upper left")
    return fig


@register("ch0-whitening")
def whitening():
    """The 2x2 example: the error against P's ellipse, and after whitening."""
    P = np.array([[0.0100, 0.0040], [0.0040, 0.0025]])
    e = np.array([-0.12, 0.15])
    u = whiten(e, P)
    fig, (a, b) = plots.new_figure(ncols=2, width=7.2, height=3.3)
    for k in (1, 2, 3):
        ex, ey = plots.ellipse_xy(P, k=k)
        a.plot(ex, ey, color=plots.CLAIM, lw=1.0, alpha=1.0 - 0.25 * k)
        t = np.linspace(0, 2 * np.pi, 200)
        b.plot(k * np.cos(t), k * np.sin(t), color=plots.CLAIM, lw=1.0, alpha=1.0 - 0.25 * k)
    sd = np.sqrt(np.diag(P))
    a.add_patch(__import__("matplotlib").patches.Rectangle(
        (-3 * sd[0], -3 * sd[1]), 6 * sd[0], 6 * sd[1], fill=False, ls="--",
        ec=plots.GREY, lw=0.8, label="per-axis 3σ box"))
    a.annotate("", xy=e, xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=plots.TRUTH, lw=1.6))
    a.set_title("error e against P (1, 2, 3σ)")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.set_aspect("equal")
    a.legend(loc="lower right")
    b.annotate("", xy=u, xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=plots.TRUTH, lw=1.6))
    b.set_title(f"whitened u = L⁻¹e = ({u[0]:.1f}, {u[1]:.1f})")
    b.set_xlabel("u₁ (σ)")
    b.set_ylabel("u₂ (σ)")
    b.set_aspect("equal")
    b.set_xlim(-7.5, 7.5)
    b.set_ylim(-7.5, 7.5)
    return fig


@register("ch0-bands")
def bands():
    """Acceptance band on the mean NIS against window length, m = 1, 2, 6."""
    Ns = np.unique(np.round(np.logspace(1, 3, 60)).astype(int))
    fig, axes = plots.new_figure(ncols=3, width=7.5, height=2.7, sharex=True)
    for ax, m in zip(axes, (1, 2, 6), strict=True):
        lo, hi = np.array([nis_band(N, m) for N in Ns]).T
        wl, wh = np.array([nis_band_wh(N, m) for N in Ns]).T
        ax.fill_between(Ns, lo / m, hi / m, color=plots.GOOD, alpha=0.2, lw=0, label="χ² band")
        ax.plot(Ns, wl / m, color=plots.GREY, ls=":", lw=1.0, label="Wilson–Hilferty")
        ax.plot(Ns, wh / m, color=plots.GREY, ls=":", lw=1.0)
        ax.axhline(1.0, color=plots.GREY, lw=0.6)
        ax.set_xscale("log")
        ax.set_title(f"m = {m}")
        ax.set_xlabel("window N (updates)")
    axes[0].set_ylabel("band on mean NIS / m")
    axes[0].legend(loc="upper right")
    return fig


def _meter_panel(ax_t, ax_b, label, q_ratio, rho, seed=DEFAULT_DRAW):
    d = meter.run(q_ratio, rho, 50, seed)
    k = np.arange(1, d.N + 1)
    err = np.array(d.truth) - np.array(d.estimate)
    env = 3 * np.array(d.sigma)
    ax_t.fill_between(k, -env, env, color=plots.CLAIM, alpha=0.3, lw=0)
    ax_t.plot(k, err, color=plots.TRUTH, lw=1.1)
    ax_t.set_title(label)
    lo, hi = d.band
    plots.band_bar(ax_b, d.mean_nis, lo, hi, label="mean NIS")
    ax_b.set_xlim(0, 2.2)
    ax_b.set_xlabel(f"mean NIS {d.mean_nis:.2f}, ρ₁ {d.rho1:.2f}", fontsize=10)


@register("ch0-meter")
def meter_figure():
    """The Overconfidence Meter at the four settings the chapter walks through."""
    fig, axes = plots.new_figure(ncols=4, nrows=2, width=9.0, height=4.2,
                                 gridspec_kw={"height_ratios": [3, 1]})
    for j, (label, q_ratio, rho) in enumerate(METER_SETTINGS):
        _meter_panel(axes[0, j], axes[1, j], label, q_ratio, rho)
        axes[0, j].set_ylim(-2.6, 2.6)
        if j:
            axes[1, j].set_yticks([])
            axes[0, j].set_yticklabels([])
    axes[0, 0].set_ylabel("error, ±3σ envelope", fontsize=10)
    for a in axes.flat:
        a.tick_params(labelsize=10)
        a.title.set_fontsize(10.5)
    fig.tight_layout()
    return fig


@register("ch0-clearance")
def clearance():
    """Lateral error densities under the claimed and the true sigma, in their true heights."""
    c = 0.25
    x = np.linspace(-1.2, 1.2, 2401)
    fig, ax = plots.new_figure(width=6.5, height=2.8)
    for s, colour, label in ((0.02, plots.CLAIM, "claimed σ = 2 cm"),
                             (0.40, plots.TRUTH, "true σ = 40 cm")):
        ax.plot(x, norm.pdf(x, scale=s), color=colour, label=label)
        ax.annotate(f"peak {norm.pdf(0, scale=s):.1f} per m", xy=(0, norm.pdf(0, scale=s)),
                    xytext=(0.06, norm.pdf(0, scale=s) + (0.5 if s > 0.1 else -1.5)),
                    color=colour, fontsize=9)
    ax.axvspan(-1.2, -c, color=plots.BAD, alpha=0.08, lw=0)
    ax.axvspan(c, 1.2, color=plots.BAD, alpha=0.08, lw=0, label="contact (|error| > 0.25 m)")
    ax.set_ylim(0, 22)
    ax.set_xlabel("lateral error (m)")
    ax.set_ylabel("density (per m)")
    ax.legend(loc="upper left")
    return fig
