"""A long-running filter in a chosen precision: does its covariance stay a covariance?

The model is the smallest one that shows the effect: a constant-velocity
track (position and velocity, time step ``dt``) observed in position by a
very precise sensor, started from a vague prior.  Each step predicts
(``F P F^T + Q``) and updates with the optimal gain; only the covariance
update differs:

``"naive"``   ``(I - K H) P``                    (``course.numerics.propagation.update_naive``)
``"joseph"``  ``(I-KH) P (I-KH)^T + K R K^T``    (``course.numerics.propagation.update_joseph``)

Everything runs in ``dtype`` (float32 is what an embedded filter uses).
The covariance does not depend on the data, so no measurements are drawn:
the run is deterministic.  Outputs are plain lists and floats.
"""

from __future__ import annotations

import numpy as np

from course.numerics.propagation import kalman_gain, update_joseph, update_naive
from course.validate import one_of, positive_float, positive_int


def run(form: str = "naive", dtype: str = "float32", steps: int = 400, dt: float = 0.1,
        p0: float = 1.0e4, r: float = 1.0e-6, q: float = 1.0e-6) -> dict:
    """Run the covariance recursion and report its health at every step.

    Parameters
    ----------
    form : {"naive", "joseph"}
    dtype : {"float32", "float64"}
    steps : int
    dt : float
        Time step, s.
    p0 : float
        Initial variance of position (m^2) and velocity ((m/s)^2).
    r : float
        Measurement variance, m^2.
    q : float
        Process-noise variance per step: ``Q = diag(q / 100, q)``.

    Returns
    -------
    dict
        ``min_eig`` (steps,) smallest eigenvalue of the symmetric part after
        each update; ``asym`` (steps,) ``||P - P^T||_F / ||P||_F``;
        ``n_bad`` steps with ``min_eig <= 0``; ``first_bad`` (or ``None``);
        ``cholesky_fails`` steps at which ``cholesky(P)`` raises;
        ``crashed_at`` the step at which the gain itself could not be computed
        (``S`` not positive definite: the filter stops), or ``None``;
        ``final_P`` (2, 2).
    """
    one_of(form, "form", ("naive", "joseph"))
    dt_ = np.dtype(one_of(dtype, "dtype", ("float32", "float64")))
    steps = positive_int(steps, "steps")
    dt, p0, r, q = (positive_float(v, name) for v, name in
                    ((dt, "dt"), (p0, "p0"), (r, "r"), (q, "q")))
    F = np.array([[1.0, dt], [0.0, 1.0]], dtype=dt_)
    Q = np.diag([q * 1e-2, q]).astype(dt_)
    H = np.array([[1.0, 0.0]], dtype=dt_)
    R = np.array([[r]], dtype=dt_)
    P = np.diag([p0, p0]).astype(dt_)
    min_eig, asym, chol_fail, crashed = [], [], 0, None
    for _ in range(steps):
        P = F @ P @ F.T + Q
        try:
            K = kalman_gain(P, H, R)
        except np.linalg.LinAlgError:          # S = H P H^T + R is no longer positive
            crashed = len(min_eig)
            break
        P = update_naive(P, K, H) if form == "naive" else update_joseph(P, K, H, R)
        P64 = P.astype(np.float64)
        min_eig.append(float(np.linalg.eigvalsh(0.5 * (P64 + P64.T)).min()))
        asym.append(float(np.linalg.norm(P64 - P64.T) / np.linalg.norm(P64)))
        try:
            np.linalg.cholesky(P64)
        except np.linalg.LinAlgError:
            chol_fail += 1
    bad = [i for i, e in enumerate(min_eig) if e <= 0.0]
    return {"form": form, "dtype": dt_.name, "steps": steps, "dt": dt, "p0": p0, "r": r, "q": q,
            "min_eig": min_eig, "asym": asym, "n_bad": len(bad),
            "first_bad": bad[0] if bad else None, "cholesky_fails": chol_fail,
            "crashed_at": crashed, "max_asym": float(max(asym)),
            "final_P": P.astype(np.float64).tolist()}
