"""Figures of Chapter 1: covariance, propagation and Mahalanobis distance."""

from __future__ import annotations

import math

import numpy as np

from course.book.figures import register
from course.numerics import propagation as pr
from course.plots import BAD, CLAIM, GOOD, GREY, TRUTH, ellipse_xy, new_figure

SAMPLES = np.array([[2, 3], [4, 7], [6, 7], [8, 11], [10, 12]], dtype=float)
S_EX = np.array([[10.0, 11.0], [11.0, 13.0]])


@register("ch1-samples-ellipse")
def samples_ellipse():
    """Worked example 1: the five samples, their mean, 1-sigma ellipse and principal axes."""
    mean, Sigma = pr.sample_moments(SAMPLES)
    axes, angle = pr.ellipse_axes(Sigma)
    fig, ax = new_figure(width=7.2, height=4.4)
    ax.scatter(SAMPLES[:, 0], SAMPLES[:, 1], color=TRUTH, zorder=3, label="samples")
    ax.plot(*mean, "+", color="k", ms=10, label="mean")
    for k, ls, name in ((1.0, "-", "1σ contour"),
                        (pr.chi2_radius(0.95, 2), "--", "95 %, Σ taken as known (χ²)"),
                        (pr.prediction_radius(0.95, 2, len(SAMPLES)), ":",
                         "95 % prediction, Σ estimated from 5 (F)")):
        ax.plot(*ellipse_xy(Sigma, mean, k=k), color=CLAIM, ls=ls, label=name)
    k95 = pr.chi2_radius(0.95, 2)
    for a, th, c, name in ((axes[0], angle, "k", "major principal axis"),
                           (axes[1], angle + math.pi / 2, BAD, "minor principal axis")):
        d = k95 * a * np.array([math.cos(th), math.sin(th)])     # drawn across the χ² contour
        ax.plot([mean[0] - d[0], mean[0] + d[0]], [mean[1] - d[1], mean[1] + d[1]], color=c,
                lw=1.6, label=name)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"semi-axes {axes[0]:.3f} m and {axes[1]:.3f} m, "
                 f"major axis at {math.degrees(angle):.1f}°")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=9)
    return fig


@register("ch1-chi2-ellipses")
def chi2_ellipses():
    """1.96-sigma against 2.448-sigma ellipses, with the fraction of 20,000 samples inside each."""
    rng = np.random.default_rng(2)
    L = np.linalg.cholesky(S_EX)
    X = rng.standard_normal((20_000, 2)) @ L.T
    from nis_lab import nis
    d2 = nis(X, S_EX)
    fig, ax = new_figure(width=5.0, height=4.2)
    ax.scatter(X[:3000, 0], X[:3000, 1], s=2, color=TRUTH, alpha=0.35, lw=0)
    for k, c, name in ((1.96, BAD, "1.96σ (the 1-D number)"),
                       (pr.chi2_radius(0.95, 2), GOOD, "2.448σ (χ²₂ at 95 %)")):
        frac = float(np.mean(d2 <= k * k))
        ax.plot(*ellipse_xy(S_EX, k=k), color=c, lw=1.8,
                label=f"{name}: {100 * frac:.1f} % of samples inside")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left")
    ax.set_title("Σ = [[10, 11], [11, 13]], 20,000 seeded samples")
    return fig


def _bench_panel(ax, res, show_legend=False):
    cloud = np.asarray(res["cloud"])
    ax.scatter(cloud[:, 0], cloud[:, 1], s=3, color=TRUTH, alpha=0.5, lw=0,
               label="samples (exact map)")
    ax.plot(res["ellipse"]["x"], res["ellipse"]["y"], color=CLAIM, lw=1.6,
            label="linearised 95 % ellipse")
    ax.plot(*res["mean_linear"], "o", color=CLAIM, ms=5, label="linearised mean")
    ax.plot(*res["mean_exact"], "x", color=BAD, ms=7, mew=2, label="exact mean")
    ax.plot([0], [0], "s", color="k", ms=4)
    ax.set_aspect("equal")
    ax.set_title(f"σθ = {res['sigma_bearing_deg']:g}°: {100 * res['inside_95']:.0f} % inside, "
                 f"shift {100 * res['shift_exact']:.1f} cm")
    if show_legend:
        ax.legend(loc="lower left", fontsize=8)


@register("ch1-bench")
def bench():
    """The Propagation Bench at the lesson's settings: r = 10 m, 0.10 m, bearing 2, 10, 25°."""
    from course.sims import propagation_bench as pb
    fig, axes = new_figure(ncols=3, width=10.5, height=4.0, sharex=True, sharey=True)
    for ax, s in zip(axes, (2.0, 10.0, 25.0), strict=True):
        _bench_panel(ax, pb.run(sigma_bearing_deg=s, seed=0), show_legend=(s == 25.0))
        ax.set_xlabel("x (m)")
    for ax in axes:                      # one frame for all three: the same metres everywhere
        ax.set_xlim(-3.0, 15.0)
        ax.set_ylim(-9.0, 16.0)
        ax.set_aspect("equal", adjustable="box")
    axes[0].set_ylabel("y (m)")
    return fig


@register("ch1-banana")
def banana():
    """Where linearisation stops: 25° of bearing noise, 20,000 samples, the arc and the ellipse."""
    from course.sims import propagation_bench as pb
    res = pb.run(sigma_bearing_deg=25.0, n=20_000, seed=1)
    fig, ax = new_figure(width=5.6, height=4.6)
    cloud = np.asarray(res["cloud"])
    ax.scatter(cloud[:, 0], cloud[:, 1], s=1.5, color=TRUTH, alpha=0.25, lw=0,
               label="20,000 samples")
    t = np.linspace(math.radians(30 - 75), math.radians(30 + 75), 200)
    ax.plot(10 * np.cos(t), 10 * np.sin(t), color=GREY, lw=0.8, ls=":", label="the arc r = 10 m")
    ax.plot(res["ellipse"]["x"], res["ellipse"]["y"], color=CLAIM, lw=1.8,
            label="linearised 95 % ellipse")
    ax.plot(*res["mean_linear"], "o", color=CLAIM, ms=6, label="linearised mean")
    ax.plot(*res["mean_exact"], "x", color=BAD, ms=8, mew=2, label="exact mean")
    ax.plot([0], [0], "s", color="k", ms=4, label="sensor")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="lower left", fontsize=7.5)
    ax.set_title(f"σθ = 25°: {100 * res['inside_95']:.0f} % of the samples inside the 95 % ellipse")
    return fig


@register("ch1-mahalanobis")
def mahalanobis():
    """Worked example 3 in metres and after whitening: same length, different verdicts."""
    from nis_lab import nis, whiten
    A, B = np.array([3.0, 2.0]), np.array([3.0, -2.0])
    k = pr.chi2_radius(0.95, 2)
    fig, (ax1, ax2) = new_figure(ncols=2, width=9.0, height=4.2)
    ax1.plot(*ellipse_xy(S_EX, k=k), color=CLAIM, label="95 % gate (ellipse of S)")
    t = np.linspace(0, 2 * math.pi, 200)
    rad = math.hypot(*A)
    ax1.plot(rad * np.cos(t), rad * np.sin(t), color=GREY, ls=":", label=f"circle |y| = {rad:.3f}")
    for y, c, name in ((A, GOOD, "A"), (B, BAD, "B")):
        ax1.annotate("", xy=y, xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=c, lw=1.8))
        ax1.text(*(y * 1.08), f"{name}: d² = {nis(y, S_EX):.3f}", color=c, fontsize=9.5)
    ax1.set_aspect("equal")
    ax1.set_title("innovation space (m)")
    ax1.legend(loc="upper left", fontsize=7.5)
    ax2.plot(k * np.cos(t), k * np.sin(t), color=CLAIM, label=f"95 % gate: radius {k:.3f}")
    for y, c, name in ((A, GOOD, "A"), (B, BAD, "B")):
        u = whiten(y, S_EX)
        ax2.annotate("", xy=u, xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=c, lw=1.8))
        ax2.text(*(u * 1.05), f"{name}: |u| = {math.sqrt(u @ u):.2f}", color=c, fontsize=9.5)
    lim = 1.25 * max(math.sqrt(u @ u) for u in (whiten(A, S_EX), whiten(B, S_EX)))
    ax2.set_xlim(-lim, lim)
    ax2.set_ylim(-lim, lim)
    ax2.set_aspect("equal")
    ax2.set_title("whitened space u = L⁻¹y (σ)")
    ax2.legend(loc="lower left", fontsize=7.5)
    return fig


@register("ch1-joseph")
def joseph():
    """Failure mode 1: smallest eigenvalue of P after each update, float32, naive against Joseph."""
    from course.sims import filter_precision as fp
    naive, jos = fp.run("naive", "float32"), fp.run("joseph", "float32")
    ref = fp.run("joseph", "float64")
    fig, (ax1, ax2) = new_figure(ncols=2, width=9.5, height=3.3)
    steps = np.arange(1, jos["steps"] + 1)
    ax1.semilogy(steps, ref["min_eig"], color=GREY, lw=3, alpha=0.5, label="float64 reference")
    ax1.semilogy(steps, jos["min_eig"], color=GOOD, label="Joseph, float32")
    nv = np.asarray(naive["min_eig"])
    ax1.semilogy(np.arange(1, nv.size + 1)[nv > 0], nv[nv > 0], "o", color=BAD,
                 label="naive, float32 (positive)")
    for i in np.flatnonzero(nv <= 0):
        ax1.axvline(i + 1, color=BAD, ls="--", lw=1)
    ax1.set_xlabel("update")
    ax1.set_ylabel("smallest eigenvalue of P")
    ax1.set_xscale("log")
    ax1.legend(fontsize=7.5)
    bad_updates = ", ".join(str(i + 1) for i in np.flatnonzero(nv <= 0))
    ax1.set_title(f"naive: eigenvalue ≤ 0 at update(s) {bad_updates}; "
                  f"stops at {naive['crashed_at'] + 1}" if naive["crashed_at"] is not None
                  else "naive")
    ax2.plot(np.arange(1, len(naive["asym"]) + 1), naive["asym"], "o-", color=BAD,
             label="naive, float32")
    ax2.axhline(1e-16, color=GOOD, ls="--",
                label="Joseph, float32: exactly 0 at every update\n"
                      "(symmetrised; line drawn at 1e-16)")
    ax2.set_yscale("log")
    ax2.set_xticks(np.arange(1, len(naive["asym"]) + 1))
    ax2.set_xlabel("update")
    ax2.set_ylabel("‖P − Pᵀ‖ / ‖P‖")
    ax2.legend(fontsize=7.5)
    return fig
