"""The house plotting style, and small drawing helpers used by every chapter.

One palette so that a colour means the same thing on every page: teal is the
filter's claim (an envelope, an ellipse), orange is reality (an error, a
sample cloud), red is least squares, teal-blue Huber, purple Cauchy.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from course.validate import symmetric  # noqa: E402

CLAIM = "#138a8a"      # what the filter says (teal)
TRUTH = "#e07b00"      # what actually happened (orange)
BAD = "#c0392b"        # a verdict of failure / least squares
GOOD = "#2e8b57"       # a verdict of health
HUBER = "#1f6fb2"
CAUCHY = "#7b3fa0"
GREY = "#777777"

STYLE = {
    "figure.dpi": 110,
    "savefig.dpi": 110,
    "font.family": "DejaVu Sans",
    "font.size": 9.5,
    "axes.titlesize": 10,
    "axes.labelsize": 9.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.25,
    "legend.frameon": False,
    "legend.fontsize": 8.5,
    "lines.linewidth": 1.4,
    "svg.hashsalt": "course",     # deterministic ids, should SVG ever be used
    "path.simplify": False,
}


def apply_style() -> None:
    matplotlib.rcParams.update(STYLE)


def new_figure(ncols=1, nrows=1, width=7.0, height=2.8, **kw):
    """A figure with the house style applied; returns (fig, axes)."""
    apply_style()
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), **kw)
    return fig, axes


def ellipse_xy(P, centre=(0.0, 0.0), k=1.0, n=200):
    """Points on the contour ``(x-c)^T P^-1 (x-c) = k^2`` of a 2x2 covariance.

    Uses the Cholesky factor: the unit circle mapped through ``L`` is the
    1-sigma contour, so no inverse and no eigen-decomposition is needed.
    """
    L = np.linalg.cholesky(symmetric(P, "P"))
    t = np.linspace(0.0, 2.0 * np.pi, n)
    circle = np.vstack([np.cos(t), np.sin(t)])
    pts = k * (L @ circle)
    return pts[0] + centre[0], pts[1] + centre[1]


def band_bar(ax, value, lo, hi, label="mean NIS", expected=1.0):
    """One horizontal bar for a window statistic against its acceptance band."""
    inside = lo <= value <= hi
    ax.axvspan(lo, hi, color=GOOD, alpha=0.15, lw=0)
    ax.axvline(expected, color=GREY, lw=0.8, ls=":")
    ax.barh([0], [value], color=GOOD if inside else BAD, height=0.5)
    ax.set_yticks([0], [label])
    ax.set_xlim(0, max(hi * 1.25, value * 1.1))
    ax.grid(False)
    return inside
