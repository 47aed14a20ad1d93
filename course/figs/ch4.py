"""Figures of Chapter 4: the fitting bench.

Every number drawn comes from :mod:`course.sims.fitting_bench` (which solves
with :mod:`irls_lab`); nothing here estimates anything.
"""

from __future__ import annotations

import numpy as np

import irls_lab as il
from course.book.figures import register
from course.plots import BAD, CAUCHY, GOOD, GREY, HUBER, new_figure
from course.sims import fitting_bench as fb

COLOURS = {"l2": BAD, "huber": HUBER, "cauchy": CAUCHY}
LABELS = {"l2": "least squares", "huber": "Huber, δ = 1", "cauchy": "Cauchy, c = 1"}


def _psi(name, r, tune=1.0):
    return {"l2": lambda: np.asarray(r, float), "huber": lambda: il.huber_psi(r, tune),
            "cauchy": lambda: il.cauchy_psi(r, tune)}[name]()


@register("ch4-bench")
def bench():
    """The preset 'Throw one outlier': points and fits, the influence panel, both share arms."""
    frame = fb.run("throw_one_outlier")
    x, y, k = np.array(frame["x"]), np.array(frame["y"]), frame["point"]
    fig, (ax, axp, axs) = new_figure(ncols=3, width=10.5, height=3.3,
                                     gridspec_kw={"width_ratios": [1.25, 1.0, 0.9]})
    ax.scatter(np.delete(x, k), np.delete(y, k), color="k", s=14, zorder=3)
    ax.scatter([x[k]], [y[k]], color="k", marker="D", s=26, zorder=3, label="point 6 (dragged)")
    xx = np.linspace(-0.3, 10.3, 20)
    for name in fb.ESTIMATORS:
        ft = frame["fits"][name]
        ax.plot(xx, ft["a"] + ft["b"] * xx, color=COLOURS[name],
                label=f"{LABELS[name]}: {ft['a']:.3f} + {ft['b']:.3f}x")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(fontsize=7, loc="upper left")
    r = np.linspace(-15, 15, 601)
    lim = 3.0
    for name in fb.ESTIMATORS:
        ft = frame["fits"][name]
        axp.plot(r, _psi(name, r), color=COLOURS[name])
        if abs(ft["psi"]) <= lim:
            axp.plot([ft["residual"]], [ft["psi"]], "o", color=COLOURS[name], ms=6)
        else:                       # off the scale: mark it at the edge, with its value
            edge = np.sign(ft["psi"]) * (lim - 0.15)
            axp.plot([ft["residual"]], [edge], "v" if edge < 0 else "^", color=COLOURS[name], ms=7)
            axp.annotate(f"L2: ψ = {ft['psi']:.1f}", (ft["residual"], edge), xytext=(6, 4),
                         textcoords="offset points", fontsize=7, color=COLOURS[name])
    axp.set_ylim(-lim, lim)
    axp.axhline(0, color=GREY, lw=0.6)
    axp.set_xlabel("residual r")
    axp.set_ylabel("influence ψ(r)")
    axp.set_title("where point 6 sits on ψ", fontsize=9)
    names = list(fb.ESTIMATORS)
    pos = np.arange(len(names))
    a = [frame["fits"][n]["share_intercept"] for n in names]
    b = [frame["fits"][n]["share_slope"] for n in names]
    axs.bar(pos - 0.2, a, width=0.38, color=[COLOURS[n] for n in names], label="intercept arm")
    axs.bar(pos + 0.2, b, width=0.38, color=[COLOURS[n] for n in names], alpha=0.45,
            hatch="//", label="slope arm")
    for p, v in zip(pos, a, strict=True):
        axs.text(p - 0.2, v + 0.01, f"{100 * v:.1f}%", ha="center", fontsize=7)
    axs.axhline(1 / len(x), color=GREY, ls=":", lw=0.9)
    axs.text(2.45, 1 / len(x) + 0.01, "1/14", fontsize=7, color=GREY, ha="right")
    axs.set_xticks(pos, ["L2", "Huber", "Cauchy"])
    axs.set_ylabel("point 6's share of the pull")
    axs.set_ylim(0, 0.58)
    axs.legend(fontsize=7, loc="upper right")
    axs.grid(False)
    fig.tight_layout()
    return fig


@register("ch4-drag")
def drag():
    """Point 6 dragged from its clean height to y = -1000: the three intercept shares."""
    x, y = fb.preset_points("reset")
    ys = np.concatenate([np.linspace(y[fb.MID_POINT], fb.DRAG_FLOOR, 60),
                         -np.logspace(np.log10(9.0), 3, 30)])
    out = fb.drag(ys)
    resid = np.abs(out["l2"]["residual"])
    order = np.argsort(resid)
    floor = np.abs(out["l2"]["residual"][59])
    fig, ax = new_figure(width=7.0, height=3.0)
    for n in fb.ESTIMATORS:
        ax.plot(resid[order], 100 * out[n]["share_intercept"][order], color=COLOURS[n],
                label=LABELS[n])
    ax.axvline(floor, color=GREY, ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.axhline(100 / x.size, color=GREY, ls="--", lw=0.7)
    ax.text(resid.min(), 100 / x.size + 1.0, "even share 1/14", fontsize=7, color=GREY)
    ax.set_xlabel("|residual| of point 6 against the L2 fit (log scale)")
    ax.set_ylabel("share of the intercept pull (%)")
    ax.legend(fontsize=7.5, loc="center right")
    ax.set_ylim(0, 55)
    return fig


def _profile(H, y, c, bs, a_lo=-150.0, a_hi=120.0, na=1351):
    """min over a of the Cauchy cost J(a, b), on a grid (the cost is cheap to evaluate)."""
    a = np.linspace(a_lo, a_hi, na)
    out = np.empty(bs.size)
    x = H[:, 1]
    for i, b in enumerate(bs):
        r = y[None, :] - a[:, None] - b * x[None, :]
        out[i] = il.cauchy_rho(r, c).sum(axis=1).min()
    return out


@register("ch4-basins")
def basins():
    """The Cauchy cost at c = 0.2 over the slope, and the two starts' costs against c."""
    x, y = fb.preset_points("throw_one_outlier")
    H = il.line_design(x)
    bs = np.linspace(-20, 22, 169)
    fig, (ax, axc) = new_figure(ncols=2, width=10.0, height=3.4)
    ax.plot(bs, _profile(H, y, 0.2, bs), color=CAUCHY)
    pair = fb.basin_pair(0.2)
    left = il.two_point_line(x, y, fb.MID_POINT - 1, fb.MID_POINT)
    third = fb.solve(H, y, "cauchy", 0.2, left).theta
    for th, label in ((pair["theta_a"], "warm start's minimum"),
                      (pair["theta_b"], "cold start's (points 6, 7)"),
                      (third, "from points 5, 6")):
        J = il.robust_cost(H, y, th, "cauchy", 0.2)
        ax.plot([th[1]], [J], "o", ms=5, color=GOOD if label.startswith("warm") else BAD)
        ax.annotate(label, (th[1], J), xytext=(0, -13), textcoords="offset points",
                    fontsize=7, ha="center")
    ax.set_xlabel("slope b")
    ax.set_ylabel("min over a of J(a, b), c = 0.2")
    ax.set_title("the Cauchy cost at c = 0.2, along the slope", fontsize=9)
    cs = np.concatenate([np.linspace(0.2, 0.5, 13), np.linspace(0.5025, 0.53, 12),
                         np.linspace(0.55, 1.0, 10)])
    pairs = fb.basin_pairs(cs)                  # warm and cold Cauchy solves, in one batch
    Ja = [p["J_a"] for p in pairs]
    Jb = [p["J_b"] for p in pairs]
    axc.plot(cs, Ja, color=GOOD, label="warm start (the Huber fit)")
    axc.plot(cs, Jb, color=BAD, ls="--", marker=".", ms=3,
             label="cold start (line through points 6 and 7)")
    fold = il.basin_fold(H, y, fb.basin_starts()[1], 0.5)[0]
    axc.axvline(fold, color=GREY, ls=":", lw=0.9)
    axc.text(fold, max(Jb) * 0.98, f" fold, c = {fold:.4f}", fontsize=7, color=GREY, va="top")
    axc.set_xlabel("Cauchy width c")
    axc.set_ylabel("converged cost J")
    axc.legend(fontsize=7.5)
    fig.tight_layout()
    return fig


# The whiteboard sketch: six good dots on y = 1 + 2x and one bad dot far out to the
# right and well below.  Far out matters: only a leverage point drags the line so far
# that a good dot carries the largest residual (it is swamped; the bad dot is masked).
WHITEBOARD_X = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 12.0)
WHITEBOARD_Y = (1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 0.0)


@register("ch4-whiteboard")
def whiteboard():
    """The six strokes: dots, the L2 line, the residual sticks, then psi for L2, Huber, Cauchy."""
    x, y = np.array(WHITEBOARD_X), np.array(WHITEBOARD_Y)
    H = il.line_design(x)
    th = il.weighted_lstsq(H, y, np.ones(x.size))
    r = y - H @ th
    worst = int(np.argmax(np.abs(r)))
    fig, (ax, axp) = new_figure(ncols=2, width=9.0, height=3.2)
    xx = np.linspace(-0.5, 12.5, 10)
    ax.plot(xx, 1 + 2 * xx, color=GREY, ls=":", lw=0.9, label="the truth")
    ax.plot(xx, th[0] + th[1] * xx, color=BAD, label="least squares")
    for i, (xi, yi, fi) in enumerate(zip(x, y, H @ th, strict=True)):
        ax.plot([xi, xi], [yi, fi], color=HUBER if i == worst else GREY,
                lw=2.2 if i == worst else 1)
    ax.scatter(x[:-1], y[:-1], color="k", s=18, zorder=3)
    ax.scatter(x[-1:], y[-1:], color=BAD, marker="x", s=40, zorder=3, label="the bad association")
    ax.set_ylim(-2, 27)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("strokes 1-3: the longest stick is on a good point", fontsize=9)
    rr = np.linspace(-6, 6, 241)
    axp.plot(rr, rr, color=BAD, label="L2: ψ = r, no ceiling")
    axp.plot(rr, il.huber_psi(rr, 1.0), color=HUBER, label="Huber: capped at δ")
    axp.plot(rr, il.cauchy_psi(rr, 1.0), color=CAUCHY, label="Cauchy: back towards 0")
    axp.set_ylim(-3, 3)
    axp.axhline(0, color=GREY, lw=0.6)
    axp.set_xlabel("residual r")
    axp.set_ylabel("pull ψ(r)")
    axp.legend(fontsize=7, loc="upper left")
    axp.set_title("strokes 4-6", fontsize=9)
    fig.tight_layout()
    return fig
