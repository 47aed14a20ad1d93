"""irls_lab fairness corpus (see fairness_nis.py for the layout).

irls_lab is a package of modules, so an entry is ``{module file: source appended to it}``:
appended to ``kernels.py``, a kernel is replaced wherever the package uses it.
"""

from __future__ import annotations

KERNELS_WHERE = '''
import numpy as _np


def _r_tune(r, t, what):
    t = as_tune(t, what)
    a = _np.asarray(r, dtype=float)
    if not _np.all(_np.isfinite(a)):
        raise ValueError("r must be finite")
    return a, t, _np.ndim(r) == 0


def _out(v, scalar):
    return float(v) if scalar else v


def huber_rho(r, delta):
    a, d, s = _r_tune(r, delta, "delta")
    q = _np.abs(a)
    return _out(_np.where(q <= d, 0.5 * a * a, d * q - 0.5 * d * d), s)


def huber_psi(r, delta):
    a, d, s = _r_tune(r, delta, "delta")
    return _out(_np.clip(a, -d, d), s)


def huber_weight(r, delta):
    a, d, s = _r_tune(r, delta, "delta")
    q = _np.abs(a)
    return _out(_np.where(q <= d, 1.0, d / _np.maximum(q, d)), s)


def cauchy_rho(r, c):
    a, c, s = _r_tune(r, c, "c")
    return _out(0.5 * c * c * _np.log1p((a / c) ** 2), s)


def cauchy_psi(r, c):
    a, c, s = _r_tune(r, c, "c")
    return _out(a / (1.0 + (a / c) ** 2), s)


def cauchy_weight(r, c):
    a, c, s = _r_tune(r, c, "c")
    return _out(1.0 / (1.0 + (a / c) ** 2), s)
'''

SCALE_SORTED = '''
import numpy as _np


def mad_sigma(r):
    a = _np.asarray(r, dtype=float)
    if a.ndim != 1 or a.size == 0 or not _np.all(_np.isfinite(a)):
        raise ValueError("r must be a non-empty finite 1-D array")
    def med(v):
        v = _np.sort(v)
        n = v.size
        return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
    return float(MAD_TO_SIGMA * med(_np.abs(a - med(a))))
'''

#: weighted_lstsq by lstsq on the scaled rows; irls as a while loop with lists.
FIT_LSTSQ = '''
import numpy as _np


def weighted_lstsq(H, z, w):
    H, z = as_design(H, z)
    w = _np.asarray(w, dtype=float)
    if w.shape != (H.shape[0],) or not _np.all(_np.isfinite(w)) or _np.any(w < 0):
        raise ValueError("weights must be (N,), finite and non-negative")
    s = _np.sqrt(w)
    A, b = H * s[:, None], z * s
    theta, _, rank, sv = _np.linalg.lstsq(A, b, rcond=None)
    if rank < H.shape[1] or sv[-1] <= 1e-12 * sv[0]:
        raise _np.linalg.LinAlgError("fewer than p independent rows carry weight")
    return theta


def irls(H, z, kernel, tune, theta0=None, scale="mad", iters=50, tol=1e-10):
    H, z = as_design(H, z)
    weight = _weight_function(kernel)
    tune = as_tune(tune, "tune")
    fixed = _check_scale(scale)
    iters = as_positive_int(iters, "iters")
    tol = _check_tol(tol)
    theta = weighted_lstsq(H, z, _np.ones(z.size)) if theta0 is None \\
        else as_theta(theta0, H.shape[1])

    def weights_at(t):
        r = z - H @ t
        s = mad_sigma(r) if fixed is None else fixed
        if not s > 0:
            raise ValueError("the MAD scale is zero")
        return _np.asarray(weight(r / s, tune), dtype=float), s

    trace, sums = [], []
    converged = False
    while len(trace) < iters:
        w, _ = weights_at(theta)
        new = weighted_lstsq(H, z, w)
        trace.append(new)
        sums.append(float(w.sum()))
        step = float(_np.max(_np.abs(new - theta)))
        theta = new
        if step < tol:
            converged = True
            break
    w, s = weights_at(theta)
    return IRLSResult(theta, w, float(s), len(trace), converged, _np.array(trace),
                      _np.array(sums))
'''

#: weighted_lstsq by QR of the rows that carry weight; irls as a for loop, preallocated traces.
FIT_QR = '''
import numpy as _np
import scipy.linalg as _sla


def weighted_lstsq(H, z, w):
    H, z = as_design(H, z)
    w = _np.asarray(w, dtype=float)
    if w.ndim != 1 or w.size != H.shape[0]:
        raise ValueError("w must have one weight per row")
    if not _np.isfinite(w).all() or (w < 0).any():
        raise ValueError("weights must be finite and >= 0")
    keep = w > 0
    p = H.shape[1]
    if keep.sum() < p:
        raise _np.linalg.LinAlgError("fewer than p rows carry weight")
    s = _np.sqrt(w[keep])
    Q, R = _sla.qr(H[keep] * s[:, None], mode="economic")
    d = _np.abs(_np.diag(R))
    if d.min() <= 1e-12 * d.max():
        raise _np.linalg.LinAlgError("rows carrying weight are not independent")
    return _sla.solve_triangular(R, Q.T @ (z[keep] * s))


def irls(H, z, kernel, tune, theta0=None, scale="mad", iters=50, tol=1e-10):
    H, z = as_design(H, z)
    wf = _weight_function(kernel)
    tune = as_tune(tune, "tune")
    fixed = _check_scale(scale)
    iters = as_positive_int(iters, "iters")
    tol = _check_tol(tol)
    N, p = H.shape
    theta = as_theta(theta0, p) if theta0 is not None else weighted_lstsq(H, z, _np.ones(N))
    T, sw = _np.empty((iters, p)), _np.empty(iters)
    done, sweeps = False, 0
    for k in range(iters):
        r = z - H @ theta
        s = fixed if fixed is not None else mad_sigma(r)
        if s == 0:
            raise ValueError("MAD scale collapsed to zero")
        w = _np.asarray(wf(r / s, tune), dtype=float)
        nxt = weighted_lstsq(H, z, w)
        T[k], sw[k] = nxt, w.sum()
        sweeps = k + 1
        moved = _np.abs(nxt - theta).max()
        theta = nxt
        if moved < tol:
            done = True
            break
    r = z - H @ theta
    s = fixed if fixed is not None else mad_sigma(r)
    if s == 0:
        raise ValueError("MAD scale collapsed to zero")
    w = _np.asarray(wf(r / s, tune), dtype=float)
    return IRLSResult(theta, w, float(s), int(sweeps), bool(done), T[:sweeps].copy(),
                      sw[:sweeps].copy())
'''

#: kernels by explicit masks; weighted_lstsq by cho-free normal... no: by QR of sqrt-scaled rows
#: with numpy; irls recursion-free with a 'changed' flag.
KERNELS_MASKS = '''
import numpy as _np


def _prep(r, tune, name):
    t = as_tune(tune, name)
    x = _np.array(r, dtype=float, ndmin=1)
    if not _np.isfinite(x).all():
        raise ValueError("non-finite residual")
    return x, t


def _ret(v, r):
    return float(v[0]) if _np.ndim(r) == 0 else v.reshape(_np.shape(r))


def huber_rho(r, delta):
    x, d = _prep(r, delta, "delta")
    out = 0.5 * x ** 2
    big = _np.abs(x) > d
    out[big] = d * (_np.abs(x[big]) - 0.5 * d)
    return _ret(out, r)


def huber_psi(r, delta):
    x, d = _prep(r, delta, "delta")
    out = x.copy()
    big = _np.abs(x) > d
    out[big] = d * _np.sign(x[big])
    return _ret(out, r)


def huber_weight(r, delta):
    x, d = _prep(r, delta, "delta")
    out = _np.ones_like(x)
    big = _np.abs(x) > d
    out[big] = d / _np.abs(x[big])
    return _ret(out, r)


def cauchy_rho(r, c):
    x, c = _prep(r, c, "c")
    return _ret(c * c / 2.0 * _np.log(1.0 + (x / c) ** 2), r)


def cauchy_psi(r, c):
    x, c = _prep(r, c, "c")
    return _ret(x * c * c / (c * c + x * x), r)


def cauchy_weight(r, c):
    x, c = _prep(r, c, "c")
    return _ret(c * c / (c * c + x * x), r)
'''

SCALE_PARTITION = '''
import numpy as _np


def mad_sigma(r):
    a = _np.asarray(r, dtype=float)
    if a.ndim != 1 or a.size < 1:
        raise ValueError("r must be 1-D and non-empty")
    if not _np.isfinite(a).all():
        raise ValueError("r must be finite")
    return float(_np.median(_np.abs(a - _np.median(a))) * MAD_TO_SIGMA)
'''

CORRECT = {
    "where_lstsq": {"kernels.py": KERNELS_WHERE, "scale.py": SCALE_SORTED,
                    "fit.py": FIT_LSTSQ},
    "masks_qr": {"kernels.py": KERNELS_MASKS, "scale.py": SCALE_PARTITION, "fit.py": FIT_QR},
    "where_qr": {"kernels.py": KERNELS_WHERE, "fit.py": FIT_QR},
    "masks_lstsq": {"kernels.py": KERNELS_MASKS, "scale.py": SCALE_SORTED,
                    "fit.py": FIT_LSTSQ},
}

WRONG = {
    # every Cauchy kernel left unwritten
    "missing_cauchy": {"kernels.py": '''
def cauchy_rho(r, c):
    raise NotImplementedError("cauchy_rho is not written yet")


def cauchy_psi(r, c):
    raise NotImplementedError("cauchy_psi is not written yet")


def cauchy_weight(r, c):
    raise NotImplementedError("cauchy_weight is not written yet")
'''},
    # irls runs a fixed number of sweeps, never testing the step
    "fixed_sweeps": {"fit.py": FIT_LSTSQ.replace(
        "        if step < tol:\n            converged = True\n            break\n",
        "        converged = step < tol\n")},
    # the scale estimated once at the start and never re-estimated
    "scale_once": {"fit.py": FIT_LSTSQ.replace(
        "    def weights_at(t):\n        r = z - H @ t\n"
        "        s = mad_sigma(r) if fixed is None else fixed\n",
        "    s0 = mad_sigma(z - H @ theta) if fixed is None else fixed\n\n"
        "    def weights_at(t):\n        r = z - H @ t\n        s = s0\n")},
    # Huber's threshold convention: weight 1 only for |r| < delta / 2 (delta read as a width)
    "huber_half_width": {"kernels.py": KERNELS_WHERE.replace(
        "def huber_weight(r, delta):\n    a, d, s = _r_tune(r, delta, \"delta\")\n",
        "def huber_weight(r, delta):\n    a, d, s = _r_tune(r, delta, \"delta\")\n"
        "    d = d / 2\n")},
    # MAD without the 1.4826 factor
    "mad_no_factor": {"scale.py": '''
import numpy as _np


def mad_sigma(r):
    a = _np.asarray(r, dtype=float)
    if a.ndim != 1 or a.size < 1 or not _np.isfinite(a).all():
        raise ValueError("r")
    return float(_np.median(_np.abs(a - _np.median(a))))
'''},
    # weighted_lstsq builds W and solves the normal equations with an inverse
    "inverse_normal_equations": {"fit.py": '''
import numpy as _np


def weighted_lstsq(H, z, w):
    H, z = as_design(H, z)
    w = as_weights(w, H.shape[0])
    W = _np.diag(w)
    A = H.T @ W @ H
    if _np.linalg.matrix_rank(A) < H.shape[1]:
        raise _np.linalg.LinAlgError("rank deficient")
    return _np.linalg.inv(A) @ (H.T @ W @ z)
'''},
    # kernels that return lists for array input (right numbers)
    "lists_from_kernels": {"kernels.py": KERNELS_WHERE.replace(
        "    return float(v) if scalar else v\n",
        "    return float(v) if scalar else _np.asarray(v).tolist()\n")},
    # kernels that accept a non-positive width (no ValueError)
    "no_tune_check": {"kernels.py": KERNELS_WHERE.replace(
        "    t = as_tune(t, what)\n", "    t = float(t)\n")},
}

#: Whole packages written from the stub alone: folders of fairness_pkgs/irls_lab/.
WHOLE: list[str] = ["qr_given", "lstsq_while", "split_scipy", "mgs_batch"]

#: Partly-wrong submissions derived from a whole package: name -> (package, patches).
WHOLE_WRONG: dict[str, tuple[str, str | dict[str, str]]] = {
    # as huber_half_width, in a package that validates and computes its own way
    "qr_given_huber_half_width": ("qr_given", {"kernels.py": '''
_right_huber_weight = huber_weight


def huber_weight(r, delta):
    return _right_huber_weight(r, delta / 2)
'''}),
}

# two_point_line returning a list (right numbers): the type, once, in its contract test
WRONG["list_from_two_point"] = {"consensus.py": '''
_array_two_point = two_point_line


def two_point_line(x, z, i, j):
    return _array_two_point(x, z, i, j).tolist()
'''}

#: Correct variants of a whole package: name -> (package, patches).
WHOLE_PATCHED: dict[str, tuple[str, str | dict[str, str]]] = {
    # basin_fold's seed solve given the Cauchy *record* (irls() documents a Kernel as a valid
    # kernel): gated, that irls() call goes to the reference, and a record of functions cannot
    # cross the channel; the worker sends the record's name (a grader bug until it did: the
    # call failed and put the session's replies out of step)
    "kernel_record_to_gated_irls": ("lstsq_while", {"instruments.py": '''
_fold_seeded_by_name = basin_fold


def basin_fold(H, z, theta0, c0, iters=100_000, tol=1e-12):
    seed = irls(H, z, CAUCHY, c0, theta0=theta0, scale=1.0, iters=iters, tol=tol)
    return _fold_seeded_by_name(H, z, seed.theta, c0, iters, tol)
'''}),
}

#: Correct submissions the grader still marks down (grader bugs, reported, not yet fixed):
#: name -> (whole package, patches).  test_fairness asserts each one still loses points, as
#: a strict expected failure, so that the fix shows up as an unexpected pass.
KNOWN_BUGS: dict[str, tuple[str, str | dict[str, str]]] = {}
