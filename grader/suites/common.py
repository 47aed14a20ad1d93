"""Input generators shared by the hidden suites (timings use ``course.timing.best_time``).

Everything random here takes the test's ``rng`` (seeded per student and per
test by the plugin), so each student gets their own inputs and a re-grade
gets the same ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def spd(rng: np.random.Generator, m: int, cond: float | None = None,
        scale: float = 1.0) -> np.ndarray:
    """A random symmetric positive-definite (m, m) matrix, optionally of a given kappa."""
    Q, _ = np.linalg.qr(rng.standard_normal((m, m)))
    if cond is None:
        eig = rng.uniform(0.2, 3.0, m)
    else:
        eig = np.geomspace(1.0, 1.0 / cond, m) if m > 1 else np.ones(1)
    S = (Q * (scale * eig)) @ Q.T
    return 0.5 * (S + S.T)


def spd_stack(rng: np.random.Generator, K: int, m: int) -> np.ndarray:
    """K random symmetric positive-definite (m, m) matrices, shape (K, m, m)."""
    A = rng.standard_normal((K, m, m))
    S = A @ np.swapaxes(A, 1, 2) + m * np.eye(m)
    return 0.5 * (S + np.swapaxes(S, 1, 2))


def indefinite(rng: np.random.Generator, m: int) -> np.ndarray:
    """Symmetric, with one negative eigenvalue: inv() returns numbers, Cholesky raises."""
    Q, _ = np.linalg.qr(rng.standard_normal((m, m)))
    eig = rng.uniform(0.5, 2.0, m)
    eig[0] = -eig[0]
    S = (Q * eig) @ Q.T
    return 0.5 * (S + S.T)


def as_record(got: Any, fields: tuple[str, ...] | list[str], what: str = "result",
              strict: bool = False) -> Any:
    """A lab's result record as it crosses the channel: a mapping with exactly ``fields``.

    A frozen dataclass arrives as a dict of its fields (``grader.sandbox.channel.Record``);
    a student may also return a plain mapping with exactly those keys.  A plain tuple or
    list of ``len(fields)`` entries in the documented field order converts too unless
    ``strict``: returning a tuple instead of the record is one decision, charged once, by
    the contract test (``strict=True``); every other test grades the values through the
    documented fields either way.
    """
    if not strict and isinstance(got, (tuple, list)) and len(got) == len(fields):
        got = dict(zip(fields, got, strict=True))
    if not isinstance(got, dict) or set(got) != set(fields):
        raise AssertionError(f"{what}: expected a record with fields {', '.join(fields)}")
    return got
