"""Figures of Chapter 5: the field guide.

The decision tree is drawn from :func:`course.sims.decision_tree.tree`, the
same plain data the chapter's table and the browser widget read; nothing here
decides anything.
"""

from __future__ import annotations

from course.book.figures import register
from course.plots import CAUCHY, GOOD, GREY, HUBER, new_figure
from course.sims import decision_tree as dt

FAMILY_COLOUR = {"ls": GOOD, "robust": HUBER, "consensus": CAUCHY}
SHORT = {"outliers": "wrong\nmeasurements?", "heavy": f"more than\n{dt.HEAVY_FRACTION}?",
         "unequal": "unequal or\ncorrelated noise?", "prior": "a prior?"}


def _layout(node, depth=0, out=None, counter=None):
    """Leaves get consecutive x; a node sits above the middle of its children."""
    if out is None:
        out, counter = [], [0]
    if "question" not in node:
        x = counter[0]
        counter[0] += 1
        out.append(("leaf", x, depth, node, None))
        return x, out
    xs = {}
    for a in dt.ANSWERS:
        xs[a], _ = _layout(node[a], depth + 1, out, counter)
    x = 0.5 * (xs["yes"] + xs["no"])
    out.append(("node", x, depth, node, xs))
    return x, out


@register("ch5-tree")
def tree():
    """The whole Estimator Decision Tree: four questions, twelve leaves."""
    _, items = _layout(dt.tree())
    fig, ax = new_figure(width=11.0, height=5.2)
    leaf_y = -5.0
    for kind, x, depth, node, xs in items:
        y = -float(depth)
        if kind == "node":
            for a, xc in xs.items():
                child = next(it for it in items if it[1] == xc and it[2] == depth + 1)
                yc = leaf_y if child[0] == "leaf" else -float(depth + 1)
                ax.plot([x, xc], [y, yc], color=GREY, lw=1.0, zorder=1)
                ax.text(0.5 * (x + xc), 0.5 * (y + yc), a, fontsize=7, color=GREY,
                        ha="center", va="center", backgroundcolor="white", zorder=2)
            ax.text(x, y, SHORT[node["question"]], fontsize=7.5, ha="center", va="center",
                    bbox={"boxstyle": "round,pad=0.3", "fc": "#f3f3f3", "ec": GREY}, zorder=3)
        else:
            family, noise, prior = node["leaf"].split("-")
            label = {"ls": "LS", "robust": "Huber\nIRLS", "consensus": "RANSAC\n→ refit"}[family]
            label += "\n" + ("WLS (R)" if noise == "wls" else "σ²I")
            label += "\n" + ("+ prior\n(MAP)" if prior == "map" else "no prior")
            ax.text(x, leaf_y, label, fontsize=6.8, ha="center", va="top", color="white",
                    bbox={"boxstyle": "round,pad=0.3", "fc": FAMILY_COLOUR[family], "ec": "none"},
                    zorder=3)
    ax.set_xlim(-0.7, max(it[1] for it in items) + 0.7)
    ax.set_ylim(leaf_y - 1.5, 0.6)
    ax.axis("off")
    return fig
