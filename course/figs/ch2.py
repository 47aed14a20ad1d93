"""Figures of Chapter 2: least squares, weighted least squares and MAP."""

from __future__ import annotations

import math

import numpy as np

from course.book.figures import register
from course.plots import BAD, CAUCHY, CLAIM, GOOD, GREY, HUBER, TRUTH, ellipse_xy, new_figure

SOURCE_COLOURS = (CLAIM, HUBER, TRUTH, CAUCHY)


@register("ch2-information-stack")
def information_stack():
    """Worked example 1 as information: each source's 1/sigma^2, stacked, for OLS, WLS and MAP."""
    from course.sims import information_bench as ib
    fig, ax = new_figure(width=7.5, height=2.9)
    for row, est in enumerate(("OLS", "WLS", "MAP")):
        res = ib.run(estimator=est)
        left = 0.0
        for name, share, c in zip(res["names"], res["shares"], SOURCE_COLOURS, strict=True):
            if share > 0:
                ax.barh(row, share, left=left, color=c, height=0.6,
                        label=name if row == 2 else None)
                if share > 0.06:
                    ax.text(left + share / 2, row, f"{100 * share:.1f} %", ha="center", va="center",
                            color="white", fontsize=8)
            left += share
        sig = "" if res["sigma"] is None else f", σ = {res['sigma']:.4f} m"
        ax.text(1.02, row, f"{res['estimate']:.3f} m{sig}", va="center", fontsize=8.5)
    ax.set_yticks([0, 1, 2], ["OLS (equal votes)", "WLS (1/σ²)", "MAP (+ prior)"])
    ax.set_xlim(0, 1.45)
    ax.set_xlabel("share of the total information")
    ax.legend(loc="lower right", ncol=4, fontsize=7.5, bbox_to_anchor=(1.0, 1.0))
    ax.grid(False)
    return fig


@register("ch2-line-fit")
def line_fit():
    """Worked example 2: the three-point line, equal weights and the third point down-weighted."""
    from wls_lab import wls
    x = np.array([0.0, 1.0, 2.0])
    z = np.array([1.0, 3.0, 4.0])
    H = np.column_stack([np.ones(3), x])
    th_ols, _ = wls(H, z)
    th_w, _ = wls(H, z, R=1.0 / np.array([1.0, 1.0, 0.01]))
    fig, ax = new_figure(width=5.0, height=3.4)
    xx = np.linspace(-0.3, 2.3, 50)
    ax.plot(xx, th_ols[0] + th_ols[1] * xx, color=BAD,
            label=f"equal weights: a = {th_ols[0]:.4f}, b = {th_ols[1]:.4f}")
    ax.plot(xx, th_w[0] + th_w[1] * xx, color=GOOD, ls="--",
            label=f"w = (1, 1, 0.01): a = {th_w[0]:.4f}, b = {th_w[1]:.4f}")
    ax.scatter(x, z, color="k", zorder=3)
    for xi, zi, yi in zip(x, z, th_ols[0] + th_ols[1] * x, strict=True):
        ax.plot([xi, xi], [zi, yi], color=GREY, lw=0.8)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper left", fontsize=7.5)
    return fig


@register("ch2-projection")
def projection():
    """Two measurements of one scalar: OLS projects orthogonally, WLS in the R^-1 inner product."""
    from wls_lab import wls
    z = np.array([3.0, 1.0])
    H = np.array([[1.0], [1.0]])
    R = np.diag([1.0, 0.16])                     # sensor 2 is 2.5x more precise
    x_ols, _ = wls(H, z)
    x_wls, _ = wls(H, z, R=np.diag(R))
    p_ols, p_wls = H @ x_ols, H @ x_wls
    fig, ax = new_figure(width=4.8, height=4.6)
    t = np.linspace(-0.5, 4.0, 10)
    ax.plot(t, t, color=GREY, label="column space of H: (x, x)")
    ax.plot(*z, "ko")
    ax.text(z[0] + 0.08, z[1], "z", fontsize=10)
    ax.plot(*p_ols, "o", color=BAD)
    ax.plot([z[0], p_ols[0]], [z[1], p_ols[1]], color=BAD,
            label=f"OLS: x̂ = {x_ols[0]:.3f} (residual orthogonal)")
    ax.plot(*p_wls, "o", color=GOOD)
    ax.plot([z[0], p_wls[0]], [z[1], p_wls[1]], color=GOOD,
            label=f"WLS: x̂ = {x_wls[0]:.3f} (orthogonal in the R⁻¹ metric)")
    d2 = float((z - p_wls) @ np.linalg.solve(R, z - p_wls))
    ax.plot(*ellipse_xy(R, centre=z, k=math.sqrt(d2)), color=CLAIM, ls=":",
            label="contour of R around z, tangent at the WLS point")
    ax.set_aspect("equal")
    ax.set_xlim(-0.3, 4.0)
    ax.set_ylim(-0.3, 4.0)
    ax.set_xlabel("measurement 1")
    ax.set_ylabel("measurement 2")
    ax.legend(loc="upper left", fontsize=7.2)
    return fig


@register("ch2-conditioning")
def conditioning():
    """Certified digits kept on NIST Longley and Wampler1 by three solvers in two precisions."""
    from course.numerics import strd
    fig, axes = new_figure(ncols=2, width=9.0, height=3.2, sharey=True)
    for ax, name in zip(axes, ("Longley", "Wampler1"), strict=True):
        d = strd.load(name)
        for i, fn in enumerate(strd.SOLVERS.values()):
            for j, (dt, c) in enumerate(((np.float64, CLAIM), (np.float32, TRUTH))):
                v = strd.digits_kept(fn(d["H"], d["z"], dt), d["theta_cert"])
                ax.bar(i + 0.38 * (j - 0.5), v, width=0.36, color=c,
                       label=(np.dtype(dt).name if i == 0 else None))
                ax.text(i + 0.38 * (j - 0.5), v + 0.2, f"{v:.1f}", ha="center", fontsize=7.5)
        ax.set_xticks(range(3), list(strd.SOLVERS))
        ax.set_title(f"{name}: κ(H) = {np.linalg.cond(d['H']):.2g}")
        ax.grid(False)
    axes[0].set_ylabel("certified digits kept")
    axes[0].legend(fontsize=8)
    return fig
