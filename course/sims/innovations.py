"""Innovation sequences with a known defect, for the whiteness demonstrations."""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter


def ar1(phi: float, N: int, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """Unit-variance AR(1) started at zero: ``v[k] = phi v[k-1] + sqrt(1 - phi^2) e[k]``.

    One draw of N normals is taken (the first is unused, since ``v[0] = 0``)
    and run through the recursion as an IIR filter with a single pole at phi.

    Parameters
    ----------
    phi : float
        Lag-1 coefficient, ``|phi| < 1``.
    N : int
        Length of the sequence.
    rng : numpy.random.Generator
        Source of the N normal draws (consumed in one call, so a seeded
        generator gives the same sequence every time).
    scale : float, optional
        Multiplies the sequence (sensor units per unit variance).

    Returns
    -------
    ndarray of float64, shape (N,)
    """
    e = rng.standard_normal(N) * math.sqrt(1 - phi * phi)
    e[0] = 0.0
    return scale * lfilter([1.0], [1.0, -phi], e)
