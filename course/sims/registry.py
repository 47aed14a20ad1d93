"""The one list of the course's interactive simulations.

Each entry names a simulation as the browser knows it (``data-sim``), the
Python model that computes its readouts, its front end in ``course/sims/js``
and the chapter that mounts it.  The command line (``python -m course.sims``),
the mount helper (:mod:`course.sims.web`), the Sphinx loader
(:mod:`course.book.simsext`) and the browser tests all read this table, so a
simulation is added in one place.

A model module offers two names:

``PARAMS``
    dict of parameter -> default (the lesson's settings).  The default's type
    is the parameter's type (``float``, ``int`` or ``str``).
``readouts(params)``
    plain-data readouts for a dict of parameters: floats, strings, ``None``;
    the same keys, with the same values, as the front end's ``compute``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path

JS_DIR = Path(__file__).resolve().parent / "js"     # package data: found wherever it is installed


@dataclass(frozen=True)
class SimSpec:
    """One simulation."""
    name: str        # data-sim value and CLI name
    module: str      # Python model offering PARAMS and readouts(params)
    chapter: str     # the chapter page that mounts it (docname)
    title: str

    @property
    def js(self):
        """Path of the front end's ES module."""
        return JS_DIR / f"{self.name}.js"

    def model(self):
        return importlib.import_module(self.module)


SIMS = {s.name: s for s in (
    SimSpec("overconfidence-meter", "course.sims.overconfidence", "book/ch0_lying_filter",
            "The Overconfidence Meter"),
    SimSpec("propagation-bench", "course.sims.propagation_bench", "book/ch1_covariance",
            "The Propagation Bench"),
    SimSpec("information-stacking", "course.sims.information_bench", "book/ch2_least_squares",
            "The Information Stacking Bench"),
    SimSpec("influence-functions", "course.sims.influence", "book/ch3_robust_costs",
            "Influence Functions"),
    SimSpec("fitting-bench", "course.sims.fitting_bench", "book/ch4_fitting_bench",
            "The Robust Fitting Bench"),
)}


def spec(name: str) -> SimSpec:
    try:
        return SIMS[name]
    except KeyError:
        raise ValueError(f"unknown simulation {name!r}; known: {sorted(SIMS)}") from None


def merge_params(defaults: dict, params: dict | None) -> dict:
    """Defaults overridden by ``params``, each coerced to its default's type.

    >>> merge_params({"N": 50, "rho": 0.0}, {"rho": 1})
    {'N': 50, 'rho': 1.0}

    Raises
    ------
    ValueError
        For a key the model does not have, or an integer parameter given a
        non-integral value.
    """
    params = dict(params or {})
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; expected some of {sorted(defaults)}")
    out = {}
    for key, default in defaults.items():
        value = params.get(key, default)
        if isinstance(default, bool) or isinstance(default, str):
            value = type(default)(value)
        elif isinstance(default, int):
            if float(value) != int(float(value)):
                raise ValueError(f"{key} must be an integer; got {value!r}")
            value = int(float(value))
        else:
            value = float(value)
        out[key] = value
    return out


def readouts(name: str, params: dict | None = None) -> dict:
    """The readouts of simulation ``name`` at ``params`` (defaults for the rest)."""
    return spec(name).model().readouts(params or {})
