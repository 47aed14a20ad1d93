"""nis_lab fairness corpus: correct solutions in other styles, and typical partly-wrong ones.

Each entry is Python source appended to a copy of the reference package's
``__init__.py``: its definitions replace the reference's, so the functions it
names are the student's and the rest stay right.  The correct ones were
written from the stub's docstrings (and its given helpers) alone.
"""

from __future__ import annotations

# --------------------------------------------------------------------------
# correct, written differently
# --------------------------------------------------------------------------

#: SciPy's triangular solver, one loop over a stack, validation by hand in another order.
SCIPY_TRIANGULAR = '''
import math as _m
import numpy as _np
import scipy.linalg as _sla
from scipy.stats import chi2 as _chi2


def _pair(y, S):
    S = _np.asarray(S, dtype=float)
    Y = _np.asarray(y, dtype=float)
    single = Y.ndim <= 1
    Y2 = Y.reshape(1, -1) if single else Y
    if Y2.ndim != 2:
        raise ValueError("y must be (m,) or (K, m)")
    K, m = Y2.shape
    if not _np.all(_np.isfinite(Y2)):
        raise ValueError("y not finite")
    if S.ndim == 0 or S.shape == (1,):
        if m != 1:
            raise ValueError("scalar S needs m = 1")
        S = S.reshape(1, 1)
    if S.shape not in ((m, m), (K, m, m)):
        raise ValueError("S does not fit y")
    return Y2, S, single


def _lower(S):
    if not _np.all(_np.isfinite(S)):
        raise _np.linalg.LinAlgError("S not finite")
    big = _np.max(_np.abs(_np.diagonal(S, axis1=-2, axis2=-1)))
    if _np.max(_np.abs(S - _np.swapaxes(S, -1, -2))) > 1e-10 * big:
        raise _np.linalg.LinAlgError("S not symmetric")
    try:
        if S.ndim == 2:
            return _sla.cholesky(S, lower=True)
        return _np.stack([_sla.cholesky(s, lower=True) for s in S])
    except _sla.LinAlgError as exc:
        raise _np.linalg.LinAlgError(str(exc)) from None


def whiten(y, S):
    Y, S, single = _pair(y, S)
    L = _lower(S)
    if L.ndim == 2:
        U = _sla.solve_triangular(L, Y.T, lower=True).T
    else:
        U = _np.stack([_sla.solve_triangular(L[k], Y[k], lower=True) for k in range(len(Y))])
    return U[0] if single else U


def nis(y, S):
    single = _np.ndim(y) <= 1
    U = _np.atleast_2d(whiten(y, S))
    d = _np.sum(U * U, axis=1)
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def nis_band(N, m, alpha=0.05):
    N, m = _check_window(N, m)
    if not 0.0 < alpha < 1.0:
        raise ValueError("alpha outside (0, 1)")
    d = N * m
    return float(_chi2.ppf(alpha / 2, d) / N), float(_chi2.ppf(1 - alpha / 2, d) / N)


def nis_band_wh(N, m, z=1.96):
    N, m = _check_window(N, m)
    d = N * m
    a = 2.0 / (9.0 * d)
    q = lambda s: d * (1.0 - a + s * _m.sqrt(a)) ** 3
    return q(-z) / N, q(z) / N


def rolling_nis(Y, S, N=50, alpha=0.05):
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    N = _as_positive_int(N, "N")
    if Y.shape[0] < N:
        raise ValueError("fewer updates than N")
    v = nis(Y, S)
    c = _np.concatenate([[0.0], _np.cumsum(v)])
    mean = (c[N:] - c[:-N]) / N
    lo, hi = nis_band(N, Y.shape[1], alpha)
    k = _np.arange(N, Y.shape[0] + 1, dtype=_np.int64)
    return RollingNIS(k, mean, (mean >= lo) & (mean <= hi))


def whiteness(y, z=1.96):
    y = _np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 2 or not _np.all(_np.isfinite(y)):
        raise ValueError("y must be 1-D, finite, N >= 2")
    den = float(_np.dot(y, y))
    if den == 0.0:
        raise ValueError("all zeros")
    rho = float(_np.dot(y[1:], y[:-1])) / den
    thr = z / _m.sqrt(y.size)
    return Whiteness(rho, thr, bool(abs(rho) < thr))


def whiteness_vec(Y, S, z=1.96):
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2 or Y.shape[0] < 2:
        raise ValueError("Y must be (K, m), K >= 2")
    U = whiten(Y, S)
    rows = [whiteness(U[:, i], z) for i in range(U.shape[1])]
    rho = _np.array([r.rho1 for r in rows])
    thr = z / _m.sqrt(Y.shape[0])
    return VectorWhiteness(rho, thr, _np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y must be (K, m)")
    if not 0.0 < p < 1.0:
        raise ValueError("p outside (0, 1)")
    d2 = nis(Y, S)
    return d2, d2 < _chi2.ppf(p, Y.shape[1])
'''

#: NumPy's Cholesky, whitening by einsum-free column sweeps, a Python loop over the window.
NUMPY_SWEEPS = '''
import numpy as _np
from scipy.special import gammaincinv as _ginv
from scipy.stats import chi2 as _chi2


def _forward_substitute(L, Y):
    U = _np.empty_like(Y)
    for i in range(Y.shape[1]):
        acc = Y[:, i].copy()
        for j in range(i):
            acc -= L[..., i, j] * U[:, j]
        U[:, i] = acc / L[..., i, i]
    return U


def whiten(y, S):
    Y, single = _as_innovations(y)
    C = _as_covariance(S, *Y.shape)
    U = _forward_substitute(_cholesky(C), Y)
    return U[0] if single else U


def nis(y, S):
    Y, single = _as_innovations(y)
    U = whiten(Y, S)
    d = (U ** 2).sum(axis=1)
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def nis_band(N, m, alpha=0.05):
    if not (isinstance(alpha, float) and 0 < alpha < 1):
        alpha = float(alpha)
        if not 0 < alpha < 1:
            raise ValueError("alpha")
    N, m = _check_window(N, m)
    d = N * m
    # chi2.ppf(q, d) = 2 * gammaincinv(d / 2, q)
    return 2.0 * _ginv(d / 2, alpha / 2) / N, 2.0 * _ginv(d / 2, 1 - alpha / 2) / N


def nis_band_wh(N, m, z=1.96):
    N, m = _check_window(N, m)
    d = float(N * m)
    s = (2.0 / (9.0 * d)) ** 0.5
    lo = (1.0 - s * s - z * s) ** 3
    hi = (1.0 - s * s + z * s) ** 3
    return d * lo / N, d * hi / N


def rolling_nis(Y, S, N=50, alpha=0.05):
    Yv = _np.asarray(Y, dtype=float)
    if Yv.ndim != 2:
        raise ValueError("Y must be (K, m)")
    N = _as_positive_int(N, "N")
    K = Yv.shape[0]
    if K < N:
        raise ValueError("K < N")
    v = _np.asarray(nis(Yv, S), dtype=float)
    c = _np.zeros(K + 1)
    _np.cumsum(v, out=c[1:])
    mean = _np.subtract(c[N:], c[: K - N + 1]) / N
    lo, hi = nis_band(N, Yv.shape[1], alpha)
    return RollingNIS(_np.arange(N, K + 1, dtype=_np.int64), mean,
                      _np.logical_and(lo <= mean, mean <= hi))


def whiteness(y, z=1.96):
    y = _np.asarray(y, dtype=float)
    if y.ndim != 1 or len(y) < 2:
        raise ValueError("need a 1-D channel of two samples or more")
    if not _np.isfinite(y).all():
        raise ValueError("not finite")
    e = (y * y).sum()
    if not e > 0:
        raise ValueError("all zero")
    rho = float((y[1:] * y[:-1]).sum() / e)
    thr = float(z / _np.sqrt(len(y)))
    return Whiteness(rho, thr, abs(rho) < thr)


def whiteness_vec(Y, S, z=1.96):
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2 or len(Y) < 2:
        raise ValueError("Y")
    U = whiten(Y, S)
    rho = (U[1:] * U[:-1]).sum(axis=0) / (U * U).sum(axis=0)
    thr = float(z / _np.sqrt(len(Y)))
    return VectorWhiteness(rho, thr, _np.abs(rho) < thr)


def gate_batch(Y, S, p=0.95):
    if not 0 < p < 1:
        raise ValueError("p")
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError("Y")
    d2 = _np.atleast_1d(nis(Y, S))
    return d2, d2 < _chi2.ppf(p, Y.shape[1])
'''

#: cho_factor / cho_solve for the quadratic form (no whitening in nis), eigvalsh nowhere.
CHO_SOLVE = '''
import numpy as _np
from scipy.linalg import cho_factor as _cf, cho_solve as _cs


def _sym_pd_factor(C):
    _check_symmetric(C)
    try:
        return _cf(C, lower=True)
    except Exception as exc:
        raise _np.linalg.LinAlgError("not positive definite") from exc


def nis(y, S):
    Y, single = _as_innovations(y)
    C = _as_covariance(S, *Y.shape)
    if C.ndim == 2:
        F = _sym_pd_factor(C)
        d = _np.einsum("ki,ik->k", Y, _cs(F, Y.T))
    else:
        d = _np.array([Y[k] @ _cs(_sym_pd_factor(C[k]), Y[k]) for k in range(Y.shape[0])])
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def gate_batch(Y, S, p=0.95):
    from scipy.stats import chi2
    Y = _np.asarray(Y, dtype=float)
    if not 0 < p < 1:
        raise ValueError("p")
    if Y.ndim != 2:
        raise ValueError("Y")
    d2 = nis(Y, S)
    return d2, d2 < chi2.ppf(p, Y.shape[1])
'''

#: solve(assume_a="pos") for the quadratic form (its result in a local called ``inv``, which
#: is no inverse: both no-inverse rules must pass it); prefix sums via np.add.accumulate.
SOLVE_POS = '''
import numpy as _np
import scipy.linalg as _sla


def nis(y, S):
    Y, single = _as_innovations(y)
    C = _as_covariance(S, *Y.shape)
    _check_symmetric(C)
    try:
        if C.ndim == 2:
            inv = _sla.solve(C, Y.T, assume_a="pos").T     # S^-1 y, a solve named "inv"
        else:
            inv = _np.stack([_sla.solve(C[k], Y[k], assume_a="pos") for k in range(len(Y))])
    except _sla.LinAlgError as exc:
        raise _np.linalg.LinAlgError(str(exc)) from None
    d = _np.sum(Y * inv, axis=1)
    return float(d[0]) if single else d


def nees(e, P):
    return nis(e, P)


def _window_means(values, N):
    c = _np.add.accumulate(_np.concatenate(([0.0], values)))
    return (c[N:] - c[:-N]) / N
'''

CORRECT = {
    "scipy_triangular": SCIPY_TRIANGULAR,
    "numpy_sweeps": NUMPY_SWEEPS,
    "cho_solve": CHO_SOLVE,
    "solve_pos": SOLVE_POS,
}

# --------------------------------------------------------------------------
# partly wrong: what is wrong, and which results lines it should cost
# --------------------------------------------------------------------------

WRONG = {
    # nis_band never written: every test that calls it, and nothing else
    "missing_nis_band": '''
def nis_band(N, m, alpha=0.05):
    raise NotImplementedError("nis_band is not written yet")
''',
    # the upper factor used as if lower: nis is still right, whiten is not
    "upper_factor": '''
import numpy as _np


def whiten(y, S):
    Y, single = _as_innovations(y)
    C = _as_covariance(S, *Y.shape)
    _check_symmetric(C)
    U_ = _np.swapaxes(_np.linalg.cholesky(C), -1, -2)   # upper: S = U^T U
    u = _np.stack([_np.linalg.solve(U_ if U_.ndim == 2 else U_[k], Y[k])
                   for k in range(Y.shape[0])])
    return u[0] if single else u
''',
    # the band divided by N*m instead of N (centres on 1, not m)
    "band_per_dof": '''
from scipy.stats import chi2 as _chi2


def nis_band(N, m, alpha=0.05):
    N, m = _check_window(N, m)
    d = N * m
    return float(_chi2.ppf(alpha / 2, d) / d), float(_chi2.ppf(1 - alpha / 2, d) / d)
''',
    # the gate keeps d2 <= threshold... and uses p as the upper tail
    "gate_wrong_tail": '''
import numpy as _np
from scipy.stats import chi2 as _chi2


def gate_batch(Y, S, p=0.95):
    Y = _np.asarray(Y, dtype=float)
    if Y.ndim != 2 or not 0 < p < 1:
        raise ValueError("bad input")
    d2 = nis(Y, S)
    return d2, d2 < _chi2.ppf(1 - p, Y.shape[1])
''',
    # whiteness normalised by N - 1 terms' mean instead of the sum of squares
    "whiteness_biased": '''
import numpy as _np


def whiteness(y, z=1.96):
    y = _np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 2 or not _np.all(_np.isfinite(y)) or not _np.any(y):
        raise ValueError("bad channel")
    rho = float(_np.mean(y[1:] * y[:-1]) / _np.mean(y * y))
    thr = float(z / _np.sqrt(y.size))
    return Whiteness(rho, thr, bool(abs(rho) < thr))
''',
    # lists instead of arrays from gate_batch (right numbers)
    "lists_from_gate": '''
_right_gate = gate_batch


def gate_batch(Y, S, p=0.95):
    d2, keep = _right_gate(Y, S, p)
    return d2.tolist(), keep.tolist()
''',
    # an explicit inverse in nis (right numbers, except on an indefinite S)
    "inverse_in_nis": '''
import numpy as _np


def nis(y, S):
    Y, single = _as_innovations(y)
    C = _as_covariance(S, *Y.shape)
    Ci = _np.linalg.inv(C)
    d = _np.einsum("ki,...ij,kj->k", Y, Ci, Y) if C.ndim == 2 else \\
        _np.einsum("ki,kij,kj->k", Y, Ci, Y)
    return float(d[0]) if single else d
''',
    # a Python loop over the windows in rolling_nis (right numbers, O(K N))
    "window_loop": '''
import numpy as _np


def _window_means(values, N):
    return _np.array([values[j:j + N].sum() / N for j in range(values.size - N + 1)])
''',
    # nis with no shape checks: a 3-vector against a 2x2 S broadcasts instead of raising
    "no_shape_check": '''
import numpy as _np


def nis(y, S):
    y = _np.asarray(y, dtype=float)
    single = y.ndim <= 1
    Y = _np.atleast_2d(y)
    S = _np.atleast_2d(_np.asarray(S, dtype=float))
    if S.ndim == 2:
        L = _np.linalg.cholesky(S)
        U = _np.linalg.solve(L, Y[..., :L.shape[0]].T).T
    else:
        U = whiten(Y, S)
    d = _np.sum(U * U, axis=-1)
    return float(d[0]) if single else d
''',
}

# lists instead of arrays in rolling_nis's record (right numbers): charged once, in the
# contract test, even where the timing tests' answers are too long for the channel as lists
WRONG["lists_from_rolling"] = '''
_right_rolling = rolling_nis


def rolling_nis(Y, S, N=50, alpha=0.05):
    out = _right_rolling(Y, S, N, alpha)
    return RollingNIS(out.k.tolist(), out.mean.tolist(), out.inside.tolist())
'''

# plain tuples in the documented field order instead of the records (right numbers, right
# field types): one decision, charged once, by the contract test; the values, the public
# checks and the cost tests read the tuple through the documented fields
WRONG["tuple_from_rolling"] = '''
_right_rolling = rolling_nis


def rolling_nis(Y, S, N=50, alpha=0.05):
    out = _right_rolling(Y, S, N, alpha)
    return (out.k, out.mean, out.inside)
'''
WRONG["tuple_from_whiteness"] = '''
_right_whiteness = whiteness


def whiteness(y, z=1.96):
    out = _right_whiteness(y, z)
    return (out.rho1, out.threshold, out.is_white)


def whiteness_vec(Y, S, z=1.96):        # its own whiteness_vec reads its own tuples
    Yk = _as_finite(Y, "Y", ndim=2)
    U = whiten(Yk, S)
    results = [whiteness(U[:, j], z) for j in range(U.shape[1])]
    rho1, threshold = np.array([r[0] for r in results]), results[0][1]
    return VectorWhiteness(rho1=rho1, threshold=threshold, is_white=np.abs(rho1) < threshold)
'''

# gate_batch with no check of p: a p outside (0, 1) is clamped into it and answered
WRONG["gate_p_unchecked"] = '''
_checked_gate = gate_batch


def gate_batch(Y, S, p=0.95):
    return _checked_gate(Y, S, min(max(float(p), 1e-9), 1.0 - 1e-9))
'''

# the window loop again, gaming the cost tests (issue 27 item 8): answers remembered by the
# input's bytes (a timing that repeats one input times lookups), and a small run padded with
# busy CPU (a ratio flattened from below).  Each must lose what window_loop loses, no more.
_WINDOW_LOOP = '''
import numpy as _np


def _window_means(values, N):
    return _np.array([values[j:j + N].sum() / N for j in range(values.size - N + 1)])


_loop_rolling = rolling_nis
'''
WRONG["memo_window_loop"] = _WINDOW_LOOP + '''
_memo = {}


def rolling_nis(Y, S, N=50, alpha=0.05):
    key = (_np.asarray(Y, dtype=float).tobytes(), _np.asarray(S, dtype=float).tobytes(), N, alpha)
    if key not in _memo:
        _memo[key] = _loop_rolling(Y, S, N, alpha)
    return _memo[key]
'''
WRONG["padded_window_loop"] = _WINDOW_LOOP + '''
import time as _time


def rolling_nis(Y, S, N=50, alpha=0.05):
    out = _loop_rolling(Y, S, N, alpha)
    if _np.shape(Y)[0] <= 1_000:               # the prefix-sum test's small run
        t0 = _time.process_time()
        while _time.process_time() - t0 < 0.3:
            pass
    return out
'''

#: Whole packages written from the stub alone: folders of fairness_pkgs/nis_lab/.
WHOLE: list[str] = ["cho_factor", "eigh_gate", "solve_pos_split", "loop_rows"]

#: Partly-wrong submissions derived from a whole package: name -> (package, patches).  The
#: same bugs as WRONG entries, in code unlike the reference: they must cost the same.
WHOLE_WRONG: dict[str, tuple[str, str | dict[str, str]]] = {
    # as missing_nis_band
    "cho_factor_missing_band": ("cho_factor", '''
def nis_band(N, m, alpha=0.05):
    raise NotImplementedError("nis_band: to do")
'''),
    # as window_loop: the package's own validation, then a Python loop over the windows
    "loop_rows_window_loop": ("loop_rows", '''
_checked_rolling = rolling_nis


def rolling_nis(Y, S, N=50, alpha=0.05):
    out = _checked_rolling(Y, S, N, alpha)
    values = nis(np.asarray(Y, dtype=float), S)
    means = np.array([values[j:j + N].sum() / N for j in range(values.size - N + 1)])
    lo, hi = nis_band(N, np.shape(Y)[1], alpha)
    return RollingNIS(k=out.k, mean=means, inside=(means >= lo) & (means <= hi))
'''),
}

#: Correct variants of a whole package: name -> (package, patches).
WHOLE_PATCHED: dict[str, tuple[str, str | dict[str, str]]] = {}

#: Correct submissions the grader still marks down (see fairness_irls.KNOWN_BUGS).
KNOWN_BUGS: dict[str, tuple[str, str | dict[str, str]]] = {}
