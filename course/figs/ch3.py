"""Figures of Chapter 3: outliers and robust cost functions."""

from __future__ import annotations

import math

import numpy as np

from course.book.figures import register
from course.plots import BAD, CAUCHY, CLAIM, GOOD, GREY, HUBER, TRUTH, new_figure

TUKEY_C = "#8c6d1f"
GM_C = "#555555"


def _four():
    from irls_lab import four_points, line_design
    x, z = four_points()
    return x, z, line_design(x)


@register("ch3-masking")
def masking():
    """Worked example 1: the least-squares line through four points and who carries the residual."""
    from irls_lab import weighted_lstsq
    x, z, H = _four()
    th = weighted_lstsq(H, z, np.ones(4))
    r = z - H @ th
    fig, (ax, bx) = new_figure(ncols=2, width=8.6, height=3.2,
                               gridspec_kw={"width_ratios": [1.5, 1]})
    xx = np.linspace(-0.3, 3.3, 20)
    ax.plot(xx, 1 + 2 * xx, color=GREY, ls="--", label="truth: z = 1 + 2x")
    ax.plot(xx, th[0] + th[1] * xx, color=BAD, label=f"least squares: {th[0]:.1f} {th[1]:+.1f} x")
    for xi, zi, ri in zip(x, z, r, strict=True):
        ax.plot([xi, xi], [zi, zi - ri], color=BAD, lw=0.8, alpha=0.6)
    ax.scatter(x[:3], z[:3], color="k", zorder=3, label="clean")
    ax.scatter(x[3:], z[3:], color=TRUTH, marker="x", s=60, zorder=3, label="bad association")
    ax.scatter([3], [7], facecolors="none", edgecolors=TRUTH, s=50, zorder=3,
               label="where it belonged")
    ax.set_xlabel("x")
    ax.set_ylabel("z")
    ax.legend(fontsize=7.5, loc="upper left")
    colours = [GREY, GREY, BAD, TRUTH]
    bx.bar(range(4), np.abs(r), color=colours)
    for i, ri in enumerate(r):
        bx.text(i, abs(ri) + 0.05, f"{ri:+.1f}", ha="center", fontsize=8)
    bx.set_xticks(range(4), [f"x = {v:.0f}" for v in x])
    bx.set_ylabel("|residual| at the least-squares fit")
    bx.set_title("largest: a clean point (swamped; the outlier is masked)", fontsize=9)
    bx.grid(False)
    return fig


def _influence_panels(params, title):
    from course.sims import influence
    out = influence.run(**params)
    r = np.array(out["curves"]["r"])
    fig, axes = new_figure(ncols=3, width=10.0, height=3.0)
    colours = {"l2": BAD, "huber": HUBER, "cauchy": CAUCHY}
    names = {"l2": "L2", "huber": f"Huber δ = {params['delta']:g}",
             "cauchy": f"Cauchy c = {params['c']:g}"}
    labels = {"rho": "ρ(r): cost", "psi": "ψ(r) = ρ′: pull", "w": "w(r) = ψ/r: weight"}
    limits = {"rho": (-0.5, 12), "psi": (-4, 4), "w": (-0.05, 1.1)}
    for ax, q in zip(axes, ("rho", "psi", "w"), strict=True):
        lo, hi = limits[q]
        n_off = 0
        for k in ("l2", "huber", "cauchy"):
            ax.plot(r, out["curves"][k][q], color=colours[k], label=names[k])
            v = out["at"][k][q]
            if v > hi:      # off the panel (L2 at r = 10): an arrow at the edge, with its value
                ax.plot([params["r"]], [hi], "^", color=colours[k], ms=5, clip_on=False)
                ax.annotate(f"{v:.3g}", (params["r"], hi), xytext=(-4, -10 - 9 * n_off),
                            textcoords="offset points", ha="right", fontsize=7.5,
                            color=colours[k])
                n_off += 1
            else:
                ax.plot([params["r"]], [v], "o", color=colours[k], ms=4)
        ax.axvline(params["r"], color=GREY, lw=0.7, ls=":")
        ax.set_title(labels[q])
        ax.set_xlabel("whitened residual r")
        ax.set_ylim(lo, hi)
    axes[1].legend(fontsize=7.5, loc="upper left")
    fig.suptitle(title, fontsize=9.5, y=1.04)
    return fig


@register("ch3-influence")
def influence_lesson():
    """The Influence Functions simulation at the lesson's settings: delta = c = 1, r = 3."""
    return _influence_panels({"delta": 1.0, "c": 1.0, "r": 3.0},
                             "δ = c = 1, marker at r = 3 (the simulation's settings)")


@register("ch3-influence-95")
def influence_95():
    """The same panels at the 95 %-efficiency constants, marker dragged out to r = 10."""
    from course.numerics.robust import tuning_constant
    d, c = tuning_constant("huber"), tuning_constant("cauchy")
    return _influence_panels({"delta": round(d, 3), "c": round(c, 4), "r": 10.0},
                             "95 %-efficiency constants, marker at r = 10")


@register("ch3-tails")
def tails():
    """|psi| of five kernels at their 95 % constants, log-log: how each treats a far residual."""
    from course.numerics import robust as R
    from irls_lab.kernels import get_kernel
    r = np.geomspace(0.05, 1e3, 600)
    fig, ax = new_figure(width=6.0, height=3.6)
    rows = [("l2", get_kernel("l2"), 1.0, BAD), ("huber", get_kernel("huber"), None, HUBER),
            ("cauchy", get_kernel("cauchy"), None, CAUCHY), ("tukey", R.TUKEY, None, TUKEY_C),
            ("geman-mcclure", R.GEMAN_MCCLURE, None, GM_C)]
    for name, k, tune, colour in rows:
        t = tune if tune is not None else R.tuning_constant(k)
        psi = np.abs(k.psi(r, t))
        psi = np.where(psi > 0, psi, np.nan)           # Tukey's exact zero has no logarithm
        lab = "L2" if name == "l2" else f"{name}, {k.tune} = {t:.4g}"
        ax.plot(r, psi, color=colour, label=lab)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-6, 2e3)
    ax.set_xlabel("whitened residual r")
    ax.set_ylabel("|ψ(r)|: the pull")
    ax.legend(fontsize=7.5, loc="lower left")
    ax.set_title("tails: slope +1, 0, −1, −3; Tukey stops at c", fontsize=9)
    return fig


def _cost_grid(kernel, tune, a, b):
    from irls_lab.kernels import get_kernel
    x, z, _ = _four()
    k = get_kernel(kernel)
    R = z[None, None, :] - a[..., None] - b[..., None] * x[None, None, :]
    return k.rho(R, tune).sum(axis=-1)


@register("ch3-basins")
def basins():
    """Four-point costs over (a, b): Huber's flat triangle, Cauchy's three basins, IRLS paths."""
    from course.numerics.robust import gnc_tls, huber_flat_region
    from irls_lab import irls, lmeds_line, weighted_lstsq
    x, z, H = _four()
    ols = weighted_lstsq(H, z, np.ones(4))
    cons = lmeds_line(x, z)
    A, Bm = np.meshgrid(np.linspace(-0.5, 4.5, 161), np.linspace(-1.5, 2.6, 161))
    fig, (ax, bx) = new_figure(ncols=2, width=10.0, height=4.0)
    J = _cost_grid("huber", 1.0, A, Bm)
    ax.contour(A, Bm, J, levels=np.linspace(5.0, 16.0, 23), colors=GREY, linewidths=0.6)
    tri = huber_flat_region(H, z, 1.0, [-1, 1, 1, -1]).vertices
    ax.fill(tri[:, 0], tri[:, 1], color=HUBER, alpha=0.35, label="J = 5: the flat minimiser set")
    for start, colour, lab in ((ols, BAD, "Huber from OLS"), (cons, GOOD, "Huber from (1, 2)")):
        res = irls(H, z, "huber", 1.0, theta0=start, scale=1.0, iters=5000, tol=1e-12)
        path = np.vstack([start, res.theta_trace])
        ax.plot(path[:, 0], path[:, 1], ".-", color=colour, ms=3, lw=1, label=lab)
    ax.plot(1, 2, "*", color="k", ms=9, label="truth (1, 2)")
    ax.set_title("Huber, δ = 1: convex, flat at the bottom")
    J = _cost_grid("cauchy", 1.0, A, Bm)
    bx.contour(A, Bm, J, levels=np.linspace(1.9, 6.0, 28), colors=GREY, linewidths=0.6)
    for start, colour, lab in ((ols, BAD, "Cauchy from OLS"), (cons, GOOD, "Cauchy from (1, 2)")):
        res = irls(H, z, "cauchy", 1.0, theta0=start, scale=1.0, iters=5000, tol=1e-12)
        path = np.vstack([start, res.theta_trace])
        bx.plot(path[:, 0], path[:, 1], ".-", color=colour, ms=3, lw=1, label=lab)
    g = gnc_tls(H, z, 1.0)
    path = np.vstack([ols, g.theta_trace])
    bx.plot(path[:, 0], path[:, 1], "s--", color=CLAIM, ms=3, lw=1, label="GNC-TLS stages")
    bx.plot(1, 2, "*", color="k", ms=9, label="truth (1, 2)")
    minima = {tuple(np.round(irls(H, z, "cauchy", 1.0, theta0=s, scale=1.0, iters=20_000,
                                  tol=1e-12).theta, 6))
              for s in ((1.0, 2.0), (1.5, -0.5), (4.0, -1.0))}
    mx = np.array(sorted(minima))
    bx.plot(mx[:, 0], mx[:, 1], "x", color="k", ms=7, mew=1.5, label="local minima")
    bx.set_title("Cauchy, c = 1: three basins")
    for a in (ax, bx):
        a.set_xlabel("intercept a")
        a.set_ylabel("slope b")
        a.legend(fontsize=7, loc="upper right", frameon=True, framealpha=0.9)
        a.grid(False)
    return fig


@register("ch3-leverage")
def leverage():
    """One bad point moved out along x: Huber's slope follows it once its arm is long enough."""
    from course.numerics.robust import leverage_sweep
    s = leverage_sweep()
    fig, (ax, bx) = new_figure(ncols=2, width=9.0, height=3.2)
    ax.plot(s["x_bad"], s["slope"], color=HUBER, label="Huber slope (δ = 1.345)")
    ax.plot(s["x_bad"], s["lmeds_slope"], color=GOOD, ls="--", label="LMedS slope")
    ax.axhline(2.0, color=GREY, lw=0.7, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel("x of the one bad point (z = 1)")
    ax.set_ylabel("fitted slope (truth 2)")
    ax.legend(fontsize=7.5)
    bx.plot(s["x_bad"], np.abs(s["u_bad"]), color=BAD, label="|its whitened residual|")
    bx.axhline(1.345, color=HUBER, lw=0.8, ls="--", label="δ = 1.345")
    bx.set_xscale("log")
    bx.set_yscale("log")
    bx2 = bx.twinx()
    bx2.plot(s["x_bad"], s["hat"], color=CLAIM, label="its leverage (hat value)")
    bx2.set_ylim(0, 1.05)
    bx2.set_ylabel("leverage")
    bx.set_xlabel("x of the one bad point")
    bx.set_ylabel("|u|")
    lines = bx.get_legend_handles_labels()
    lines2 = bx2.get_legend_handles_labels()
    bx.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=7, loc="center left")
    return fig


@register("ch3-efficiency")
def efficiency_curves():
    """Asymptotic efficiency at the Gaussian against each kernel's constant, with the 95 % roots."""
    from course.numerics import robust as R
    fig, ax = new_figure(width=6.0, height=3.4)
    rows = (("huber", HUBER, np.linspace(0.1, 3.0, 24)),
            ("cauchy", CAUCHY, np.linspace(0.2, 6, 24)),
            (R.TUKEY, TUKEY_C, np.linspace(1.0, 9.0, 24)),
            (R.GEMAN_MCCLURE, GM_C, np.linspace(0.3, 7.0, 24)))
    for k, colour, grid in rows:
        eff = [R.efficiency(k, t) for t in grid]
        root = R.tuning_constant(k)
        name = k if isinstance(k, str) else k.name
        ax.plot(grid, eff, color=colour, label=f"{name}: {root:.4g}")
        ax.plot([root], [0.95], "o", color=colour, ms=4)
    ax.axhline(0.95, color=GREY, lw=0.8, ls=":")
    ax.set_xlabel("tuning constant (σ)")
    ax.set_ylabel("efficiency at the Gaussian")
    ax.set_ylim(0.4, 1.01)
    ax.legend(fontsize=7.5, loc="lower right", title="95 % at", title_fontsize=7.5)
    return fig


@register("ch3-gate")
def gate():
    """Weight against whitened residual: the chi-square gate (hard), Huber and Cauchy (soft)."""
    from scipy.stats import chi2

    from course.numerics.robust import tuning_constant
    from irls_lab import cauchy_weight, huber_weight
    tau = math.sqrt(chi2.ppf(0.95, 1))
    d, c = tuning_constant("huber"), tuning_constant("cauchy")
    u = np.linspace(0, 8, 801)
    fig, (ax, bx) = new_figure(ncols=2, width=9.0, height=3.0)
    ax.plot(u, np.where(u <= tau, 1.0, 0.0), color=BAD, label=f"95 % gate, |u| ≤ {tau:.2f}")
    ax.plot(u, huber_weight(u, d), color=HUBER, label=f"Huber, δ = {d:.3f}")
    ax.plot(u, cauchy_weight(u, c), color=CAUCHY, label=f"Cauchy, c = {c:.4f}")
    ax.set_xlabel("whitened residual |u|")
    ax.set_ylabel("weight")
    ax.legend(fontsize=7.5)
    bx.plot(u, np.minimum(0.5 * u * u, 0.5 * tau * tau), color=BAD, label="truncated LS (the gate)")
    from irls_lab.kernels import get_kernel
    bx.plot(u, get_kernel("huber").rho(u, d), color=HUBER, label="Huber")
    bx.plot(u, get_kernel("cauchy").rho(u, c), color=CAUCHY, label="Cauchy")
    bx.set_xlabel("whitened residual |u|")
    bx.set_ylabel("cost ρ")
    bx.legend(fontsize=7.5)
    return fig


@register("ch3-forty")
def forty():
    """Forty points, 15 % outliers, twice: mid-range and far-end outliers, Huber from OLS."""
    from course.numerics.robust import forty_fits, forty_points
    from irls_lab import line_design, weighted_lstsq
    fig, axes = new_figure(ncols=3, width=11.0, height=3.2)
    xx = np.linspace(0, 10, 10)
    hist_bins = np.linspace(1.0, 2.2, 61)
    for ax, where in ((axes[0], "mid"), (axes[1], "end")):
        d = forty_points(where)
        H = line_design(d.x)
        fits = forty_fits(where)["Huber, least-squares start"]
        z = d.Z[0]
        ols = weighted_lstsq(H, z, np.ones(z.size))
        hub = fits.theta[0]
        good = np.ones(z.size, bool)
        good[d.bad[0]] = False
        ax.scatter(d.x[good], z[good], s=10, color="k")
        ax.scatter(d.x[~good], z[~good], s=22, marker="x", color=TRUTH)
        ax.plot(xx, ols[0] + ols[1] * xx, color=BAD, label=f"OLS slope {ols[1]:.3f}")
        ax.plot(xx, hub[0] + hub[1] * xx, color=HUBER, label=f"Huber slope {hub[1]:.3f}")
        ax.set_title(f"outliers {'mid-range' if where == 'mid' else 'at the far end'} (one draw)")
        ax.set_xlabel("x")
        ax.legend(fontsize=7.5, loc="upper left")
        slopes = fits.theta[:, 1]
        axes[2].hist(slopes, bins=hist_bins, color=HUBER if where == "mid" else TRUTH, alpha=0.6,
                     label=f"{where}: mean {slopes.mean():.3f}")
    axes[2].axvline(2.0, color=GREY, ls=":")
    axes[2].set_title(f"Huber slopes over {d.Z.shape[0]:,} draws each")
    axes[2].set_xlabel("slope (truth 2)")
    axes[2].legend(fontsize=7.5)
    return fig


@register("ch3-barron")
def barron():
    """Barron's family: one shape parameter spans L2, Charbonnier, Cauchy, Geman-McClure, Welsch."""
    from course.numerics.robust import BARRON_CASES, barron_rho
    r = np.linspace(-6, 6, 601)
    fig, (ax, bx) = new_figure(ncols=2, width=9.0, height=3.0)
    colours = (BAD, HUBER, CAUCHY, GM_C, TUKEY_C)
    for (alpha, name), colour in zip(BARRON_CASES.items(), colours, strict=True):
        rho = barron_rho(r, alpha, 1.0)
        psi = np.gradient(rho, r)
        lab = f"α = {alpha:g}: {name}" if math.isfinite(alpha) else f"α → −∞: {name}"
        ax.plot(r, rho, color=colour, label=lab)
        bx.plot(r, psi, color=colour)
    ax.set_ylim(0, 6)
    ax.set_title("ρ(r, α, c = 1)")
    bx.set_title("ψ = ∂ρ/∂r")
    ax.legend(fontsize=7)
    for a in (ax, bx):
        a.set_xlabel("r")
    return fig
