"""Input generators and measurements shared by the hidden suites.

Everything random here takes the test's ``rng`` (seeded per student and per
test by the plugin), so each student gets their own inputs and a re-grade
gets the same ones.
"""

from __future__ import annotations

import time

import numpy as np


def spd(rng, m, cond=None, scale=1.0):
    """A random symmetric positive-definite (m, m) matrix, optionally of a given kappa."""
    Q, _ = np.linalg.qr(rng.standard_normal((m, m)))
    if cond is None:
        eig = rng.uniform(0.2, 3.0, m)
    else:
        eig = np.geomspace(1.0, 1.0 / cond, m) if m > 1 else np.ones(1)
    S = (Q * (scale * eig)) @ Q.T
    return 0.5 * (S + S.T)


def spd_stack(rng, K, m):
    A = rng.standard_normal((K, m, m))
    S = A @ np.swapaxes(A, 1, 2) + m * np.eye(m)
    return 0.5 * (S + np.swapaxes(S, 1, 2))


def indefinite(rng, m):
    """Symmetric, with one negative eigenvalue: inv() returns numbers, Cholesky raises."""
    Q, _ = np.linalg.qr(rng.standard_normal((m, m)))
    eig = rng.uniform(0.5, 2.0, m)
    eig[0] = -eig[0]
    S = (Q * eig) @ Q.T
    return 0.5 * (S + S.T)


def fastest_of(call, repeats=3):
    """Smallest wall time of ``repeats`` calls (the least disturbed run)."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t)
    return best


def as_record(got, fields, what="result"):
    """A lab's result record as it crosses the channel: a mapping with exactly ``fields``.

    A frozen dataclass arrives as a dict of its fields (``grader.channel.Record``);
    a student may also return a plain mapping with exactly those keys.
    """
    if not isinstance(got, dict) or set(got) != set(fields):
        raise AssertionError(f"{what}: expected a record with fields {', '.join(fields)}")
    return got
