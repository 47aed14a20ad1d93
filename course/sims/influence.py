"""Influence Functions: rho, psi and w of least squares, Huber and Cauchy, side by side.

The lesson's Chapter 3 simulation.  Three controls -- Huber's ``delta``,
Cauchy's ``c`` and a residual ``r`` (all whitened, in sigmas) -- and three
panels: the cost ``rho`` each kernel charges, the pull ``psi = rho'`` it
exerts and the IRLS weight ``w = psi / r`` it implements, with ``r``
marked.  The functions are the lab's (``irls_lab.kernels``): this module
only evaluates them and packs the numbers.

Everything returned is plain JSON data with stable keys, so the browser
version can be checked number for number against :func:`run` and
:func:`readouts`:

``run(...)["at"][kernel][quantity]``        the value at ``r``
``run(...)["curves"]["r"]``                 the abscissae of the curves
``run(...)["curves"][kernel][quantity]``    the curves, one value per abscissa
``run(...)["psi_limit"][kernel]``           ``psi`` as ``r -> +inf`` (None: unbounded)
``run(...)["psi_max"][kernel]``             ``sup |psi|`` (None: unbounded)
``readouts(params)``                        the nine values at ``r`` as one flat dict

with ``kernel`` in :data:`KERNELS` and ``quantity`` in :data:`QUANTITIES`.
``PARAMS`` holds the lesson's settings (the simulation registry's contract)
and ``CONTROLS`` the ranges a front end offers.
"""

from __future__ import annotations

import math

import numpy as np

from course.sims.registry import merge_params
from irls_lab.kernels import get_kernel

KERNELS = ("l2", "huber", "cauchy")
QUANTITIES = ("rho", "psi", "w")
# The lesson's settings, and the ranges a front end offers (whitened units).
CONTROLS = {
    "delta": {"label": "Huber δ", "default": 1.0, "min": 0.1, "max": 5.0, "step": 0.05},
    "c": {"label": "Cauchy c", "default": 1.0, "min": 0.1, "max": 5.0, "step": 0.05},
    "r": {"label": "residual r", "default": 3.0, "min": -10.0, "max": 10.0, "step": 0.1},
}
PARAMS = {name: spec["default"] for name, spec in CONTROLS.items()}
R_MAX = 10.0           # the curves span [-R_MAX, R_MAX]: "drag the marker out to r = 10"
N_CURVE = 401          # odd, so r = 0 is a sample


def _check(delta, c, r):
    out = {}
    for name, v in (("delta", delta), ("c", c), ("r", r)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number; got {v!r}")
        out[name] = float(v)
    if out["delta"] <= 0 or out["c"] <= 0:
        raise ValueError("delta and c must be positive")
    return out


def _values(kernel, tune, r):
    k = get_kernel(kernel)
    return {"rho": k.rho(r, tune), "psi": k.psi(r, tune), "w": k.weight(r, tune)}


def _tunes(p):
    return {"l2": 1.0, "huber": p["delta"], "cauchy": p["c"]}   # l2 ignores its constant


def run(delta: float = 1.0, c: float = 1.0, r: float = 3.0, r_max: float = R_MAX,
        n: int = N_CURVE) -> dict:
    """One setting of the simulation: the values at ``r`` and the curves to draw.

    Parameters
    ----------
    delta : float
        Huber threshold, whitened units (> 0).
    c : float
        Cauchy width, whitened units (> 0).
    r : float
        The marked residual, whitened units.
    r_max : float
        The curves span ``[-r_max, r_max]`` (> 0).
    n : int
        Samples per curve (>= 3).

    Returns
    -------
    dict
        ``params``, ``at``, ``curves``, ``psi_limit`` and ``psi_max`` (see the
        module docstring); floats, lists of floats and None only.

    Raises
    ------
    ValueError
        If a parameter is not a finite number, ``delta``, ``c`` or
        ``r_max`` is not positive, or ``n < 3``.

    Examples
    --------
    >>> out = run(delta=1.0, c=1.0, r=10.0)
    >>> out["at"]["huber"]["psi"], round(out["at"]["cauchy"]["psi"], 5)
    (1.0, 0.09901)
    """
    p = _check(delta, c, r)
    if not (isinstance(r_max, (int, float)) and math.isfinite(r_max) and r_max > 0):
        raise ValueError(f"r_max must be positive and finite; got {r_max!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 3:
        raise ValueError(f"n must be an integer >= 3; got {n!r}")
    tunes = _tunes(p)
    grid = np.linspace(-float(r_max), float(r_max), n)
    at = {k: {q: float(v) for q, v in _values(k, tunes[k], p["r"]).items()} for k in KERNELS}
    curves = {"r": grid.tolist()}
    for k in KERNELS:
        curves[k] = {q: np.asarray(v, dtype=float).tolist()
                     for q, v in _values(k, tunes[k], grid).items()}
    return {
        "params": {**p, "r_max": float(r_max), "n": n},
        "at": at,
        "curves": curves,
        # psi at +infinity: least squares grows without bound, Huber saturates at delta,
        # Cauchy redescends to 0 (like c^2 / r); its largest pull is c / 2, at r = c
        "psi_limit": {"l2": None, "huber": p["delta"], "cauchy": 0.0},
        "psi_max": {"l2": None, "huber": p["delta"], "cauchy": p["c"] / 2.0},
    }


def readouts(params: dict | None = None) -> dict:
    """The nine numbers a reader reads off at ``r``, flat: ``{"huber_psi": 1.0, ...}``.

    Parameters
    ----------
    params : dict, optional
        Any of ``PARAMS`` (``delta``, ``c``, ``r``); the rest take the
        lesson's settings.

    Returns
    -------
    dict
        Keys ``f"{kernel}_{quantity}"`` for every kernel and quantity.

    Examples
    --------
    >>> readouts({"r": 2.0})["huber_w"]
    0.5
    """
    p = merge_params(PARAMS, params)
    p = _check(p["delta"], p["c"], p["r"])
    tunes = _tunes(p)
    return {f"{k}_{q}": float(v) for k in KERNELS
            for q, v in _values(k, tunes[k], p["r"]).items()}
