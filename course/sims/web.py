"""Mounting a simulation: from a chapter cell, in the built site and in Jupyter.

A chapter cell ends with ``Sim("overconfidence-meter", q_ratio=1.0, ...)``.
Its HTML (``_repr_html_``) is one element carrying the simulation's name and
the chapter's parameters as data::

    <div class="course-sim" data-sim="overconfidence-meter" data-params='{"q_ratio": 1.0, ...}'>

In the built site the loader (``course/sims/js/loader.js``, registered by
:mod:`course.book.simsext`) finds it and calls the simulation's ``render``.
In JupyterLab, ``Sim(...).widget()`` returns an ``anywidget.AnyWidget``
running the same front end, its parameters synchronised as traits.

The front ends are ES modules in ``course/sims/js`` on the anywidget
contract (``export default { render({ model, el }) }``, plus ``compute``).
They share ``common.js`` through one import line; :func:`esm_source` and
:func:`classic_source` inline it, so neither path needs a bundler or a
network:

* :func:`esm_source` -- one self-contained ES module (anywidget's ``_esm``,
  and ``_static/sims/esm/NAME.js`` in the site);
* :func:`classic_source` -- the same code as a classic script that registers
  the module in ``window.CourseSims.modules[NAME]`` (``_static/sims/NAME.js``;
  classic scripts, unlike module scripts, also load from ``file://``).

The inliner accepts only the forms the front ends use (its rules are checked,
not assumed): ``import { a, b as c } from "./common.js";`` lines, and
top-level ``export function|const|let|class NAME`` and ``export default``.
"""

from __future__ import annotations

import html
import json
import re

from course.sims.registry import JS_DIR, SIMS, merge_params, spec

COMMON = JS_DIR / "common.js"
LOADER = JS_DIR / "loader.js"

_IMPORT = re.compile(r'^import\s*\{([^}]*)\}\s*from\s*"\./common\.js";[ \t]*$', re.M)
_EXPORT = re.compile(r"^export\s+(function\*?|const|let|class)\s+([A-Za-z_$][\w$]*)", re.M)
_DEFAULT = re.compile(r"^export\s+default\s+", re.M)


def _reject_leftovers(text: str, what: str) -> None:
    bad = re.search(r"^\s*(import|export)\b.*$", text, re.M)
    if bad:
        raise ValueError(f"{what}: the inliner does not handle {bad.group(0).strip()!r}")


def inline_common(common: str) -> str:
    """``common.js`` as one block, ``const __common__ = (() => {...; return {exports}})();``.

    Its top-level ``export`` keywords are dropped and the exported names
    returned, so its private helpers stay private to the block.
    """
    names = [m.group(2) for m in _EXPORT.finditer(common)]
    body = _EXPORT.sub(lambda m: f"{m.group(1)} {m.group(2)}", common)
    _reject_leftovers(body, COMMON.name)
    return "const __common__ = (() => {\n" + body + f"\nreturn {{ {', '.join(names)} }};\n}})();\n"


def _destructure(m: re.Match) -> str:
    names = [n.strip() for n in m.group(1).split(",") if n.strip()]
    parts = [n.replace(" as ", ": ") if " as " in n else n for n in names]
    return f"const {{ {', '.join(parts)} }} = __common__;"


def bundle_esm(src: str, common: str, label: str = "module") -> str:
    """An ES module whose ``import {...} from "./common.js"`` lines are replaced by ``common``.

    Raises
    ------
    ValueError
        If ``src`` holds an import or export the inliner does not handle.
    """
    body = _IMPORT.sub(_destructure, src)
    _reject_leftovers(_EXPORT.sub("", _DEFAULT.sub("", body)), label)
    if body == src:
        return src
    return f"// {label}: built from course/sims/js with common.js inlined\n" + inline_common(
        common) + body


def bundle_classic(esm: str, name: str) -> str:
    """A self-contained ES module as a classic script that registers it.

    The module's exports become ``window.CourseSims.modules[name]`` (its
    default export as ``default``).
    """
    exported = [m.group(2) for m in _EXPORT.finditer(esm)]
    if not _DEFAULT.search(esm):
        raise ValueError(f"{name}: no default export")
    body = _EXPORT.sub(lambda m: f"{m.group(1)} {m.group(2)}", esm)
    body = _DEFAULT.sub("const __default__ = ", body)
    _reject_leftovers(body, name)
    members = ", ".join(["default: __default__"] + exported)
    return ("(function () {\n\"use strict\";\n" + body
            + "\nconst reg = window.CourseSims || (window.CourseSims = {});\n"
            + f"(reg.modules || (reg.modules = {{}}))[{json.dumps(name)}] = {{ {members} }};\n"
            + "})();\n")


def esm_source(name: str) -> str:
    """Simulation ``name``'s front end as one self-contained ES module (anywidget's ``_esm``)."""
    return bundle_esm(spec(name).js.read_text(encoding="utf8"),
                      COMMON.read_text(encoding="utf8"), f"{name}.js")


def classic_source(name: str) -> str:
    """The same front end as a classic script registering ``CourseSims.modules[name]``."""
    return bundle_classic(esm_source(name), name)


class Sim:
    """A simulation mounted with a chapter's parameters.

    Parameters
    ----------
    name : str
        A key of :data:`course.sims.registry.SIMS` (the ``data-sim`` value).
    **params
        The chapter's settings; the model's ``PARAMS`` give the rest.

    Examples
    --------
    >>> sim = Sim("information-stacking", estimator="WLS", sigma_ultrasonic=1.0)
    >>> sim.params["prior_sigma"], 'data-sim="information-stacking"' in sim._repr_html_()
    (0.2, True)
    """

    def __init__(self, name: str, **params):
        self.spec = spec(name)
        self.name = name
        self.params = merge_params(self.spec.model().PARAMS, params)
        self.readouts = self.spec.model().readouts(self.params)   # fails here on bad params

    def _repr_html_(self) -> str:
        data = html.escape(json.dumps(self.params), quote=True)
        return (f'<div class="course-sim" data-sim="{self.name}" data-params="{data}">'
                f'<p class="sim-fallback">{html.escape(self.spec.title)}: this interactive '
                'simulation needs JavaScript.</p></div>')

    def widget(self):
        """An ``anywidget.AnyWidget`` running the same front end (for JupyterLab)."""
        import anywidget
        import traitlets

        kinds = {float: traitlets.Float, int: traitlets.Int, str: traitlets.Unicode}
        traits = {k: kinds[type(v)](v).tag(sync=True) for k, v in self.params.items()}
        cls = type(f"Sim_{self.name.replace('-', '_')}", (anywidget.AnyWidget,),
                   {"_esm": esm_source(self.name), **traits})
        return cls()


def site_files() -> dict:
    """Relative path -> text of every file the site serves under ``_static/sims``."""
    out = {"loader.js": LOADER.read_text(encoding="utf8")}
    for name in SIMS:
        out[f"{name}.js"] = classic_source(name)
        out[f"esm/{name}.js"] = esm_source(name)
    return out
