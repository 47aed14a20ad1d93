"""Deterministic figures: one registry, one renderer, rendered once per build.

A figure is a zero-argument function in ``course/figs/<chapter>.py``,
registered under a stable name that starts with its module's name
(``@register("ch0-meter")`` in ``course/figs/ch0.py``); it computes what it
draws from the shared models with fixed seeds.

There is one path from a builder to a PNG, :func:`build`, and two callers:

* the chapter that shows the figure calls :func:`glue_figure` (render, save
  into ``_build/figures``, glue for ``{glue:figure}``) -- during ``make book``
  this is the only place a figure is rendered, once, by the page that shows
  it, and the execution cache keeps it until the code changes;
* ``make figures`` (``python -m course.book.figures``) renders every
  registered figure without building the book.

PNGs are written with the matplotlib version stripped from their metadata,
so two renderings on the same stack are byte-identical.  Looking a figure up
imports only its own chapter's module, so a chapter does not pay for the
imports of every other chapter's figures.

Usage::

    python -m course.book.figures --out _build/figures [--only NAME ...]
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Callable
from pathlib import Path

from course.paths import FIGURES

__all__ = ["register", "builder", "load_all", "render_png", "build", "glue_figure", "main"]

REGISTRY: dict[str, Callable] = {}
FIGURE_MODULES = "course.figs"


def register(name: str):
    """Decorator: register a zero-argument figure builder under ``name``.

    ``name`` starts with the short name of the module that defines it
    (``"ch0-meter"`` lives in ``course.figs.ch0``), which is how
    :func:`builder` finds it without importing every figure module.
    """
    def deco(fn):
        module = fn.__module__.rsplit(".", 1)[-1]
        if fn.__module__.startswith(FIGURE_MODULES + ".") and not name.startswith(module + "-"):
            raise ValueError(f"figure {name!r} defined in {fn.__module__} must be named "
                             f"'{module}-...'")
        if name in REGISTRY and REGISTRY[name] is not fn:
            raise KeyError(f"figure {name!r} registered twice")
        REGISTRY[name] = fn
        fn.figure_name = name
        return fn
    return deco


def builder(name: str) -> Callable:
    """The registered builder of figure ``name`` (imports only its module)."""
    if name not in REGISTRY:
        module = name.split("-", 1)[0]
        try:
            importlib.import_module(f"{FIGURE_MODULES}.{module}")
        except ModuleNotFoundError:
            pass
    if name not in REGISTRY:
        raise KeyError(f"no figure named {name!r}; known: {sorted(load_all())}")
    return REGISTRY[name]


def load_all() -> dict[str, Callable]:
    """Import every module of :mod:`course.figs` so their figures register."""
    package = importlib.import_module(FIGURE_MODULES)
    for info in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"{FIGURE_MODULES}.{info.name}")
    return REGISTRY


def render_png(fig, path: Path) -> Path:
    """Save ``fig`` as a PNG without volatile metadata, and close it."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata={"Software": None}, bbox_inches="tight")
    plt.close(fig)
    return path


def build(name: str, out: Path = FIGURES) -> Path:
    """Render figure ``name`` into ``out/<name>.png``; returns the path."""
    return render_png(builder(name)(), Path(out) / f"{name}.png")


def glue_figure(name: str) -> None:
    """Render figure ``name``, save it, and glue it for ``{glue:figure} name``.

    Returns nothing, so a cell that ends with this call shows no output.
    """
    from IPython.display import Image
    from myst_nb import glue

    path = build(name)
    glue(name, Image(filename=str(path)), display=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Render every course figure (no book build).")
    ap.add_argument("--out", type=Path, default=FIGURES)
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    names = sorted(load_all()) if not args.only else args.only
    for name in names:
        path = build(name, args.out)
        print(f"{name:40s} -> {path}")
    print(f"{len(names)} figures written to {args.out}")
    return 0


if __name__ == "__main__":
    # Run the registry of the importable module, not of this __main__ copy,
    # because the figure modules register with ``course.book.figures``.
    from course.book.figures import main as _main

    sys.exit(_main())
