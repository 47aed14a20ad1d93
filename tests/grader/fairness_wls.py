"""wls_lab fairness corpus (see fairness_nis.py for the layout)."""

from __future__ import annotations

_PREP = '''
import numpy as _np
import scipy.linalg as _sla


def _mat(C, size, name):
    """C as an (size, size) covariance, or None for the identity."""
    if C is None:
        return None
    C = _np.asarray(C, dtype=float)
    if not _np.all(_np.isfinite(C)):
        raise _np.linalg.LinAlgError(name + " not finite")
    if C.ndim == 0:
        C = _np.full(size, float(C))
    if C.ndim == 1:
        if C.shape != (size,):
            raise ValueError(name + " variances of the wrong length")
        if not _np.all(C > 0):
            raise _np.linalg.LinAlgError(name + " variances not positive")
        return _np.diag(C)
    if C.shape != (size, size):
        raise ValueError(name + " of the wrong shape")
    if _np.max(_np.abs(C - C.T)) > 1e-10 * _np.max(_np.abs(_np.diag(C))):
        raise _np.linalg.LinAlgError(name + " not symmetric")
    return C


def _hz(H, z):
    H = _np.asarray(H, dtype=float)
    if H.ndim == 1:
        H = H[:, None]
    z = _np.asarray(z, dtype=float)
    if H.ndim != 2 or z.shape != (H.shape[0],):
        raise ValueError("H and z do not fit")
    if not (_np.all(_np.isfinite(H)) and _np.all(_np.isfinite(z))):
        raise ValueError("not finite")
    return H, z
'''

#: wls by solve(assume_a="pos") on the information matrix; covariance by cho_solve with I.
SOLVE_POS = _PREP + '''

def _chol(A):
    try:
        return _np.linalg.cholesky(A)
    except _np.linalg.LinAlgError:
        raise
    except Exception as exc:
        raise _np.linalg.LinAlgError(str(exc)) from None


def wls(H, z, R=None, x0=None, P0=None):
    H, z = _hz(H, z)
    m, n = H.shape
    if (x0 is None) != (P0 is None):
        raise ValueError("x0 and P0 go together")
    Rm = _mat(R, m, "R")
    if Rm is None:
        A, b = H, z
    else:
        L = _chol(Rm)
        A = _sla.solve_triangular(L, H, lower=True)
        b = _sla.solve_triangular(L, z, lower=True)
    Lam, eta = A.T @ A, A.T @ b
    if x0 is not None:
        x0 = _np.asarray(x0, dtype=float)
        if x0.shape != (n,):
            raise ValueError("x0 of the wrong length")
        L0 = _chol(_mat(P0, n, "P0"))
        B = _sla.solve_triangular(L0, _np.eye(n), lower=True)    # L0^-1 rows: the prior's
        Lam = Lam + B.T @ B                                      # whitened pseudo-rows
        eta = eta + B.T @ (B @ x0)
    try:
        Lf = _np.linalg.cholesky(Lam)
    except _np.linalg.LinAlgError:
        raise
    if _np.min(_np.diag(Lf)) <= 1e-7 * _np.max(_np.diag(Lf)):      # cond(Lam) ~ 1/eps
        raise _np.linalg.LinAlgError("rank deficient")
    x = _sla.solve(Lam, eta, assume_a="pos")
    Li = _sla.solve_triangular(Lf, _np.eye(n), lower=True)
    return x, Li.T @ Li


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H, z = _hz(H, z)
    m, n = H.shape
    s = _np.broadcast_to(_np.asarray(sigma, dtype=float), (m,)) if _np.ndim(sigma) == 0 \\
        else _np.asarray(sigma, dtype=float)
    if s.shape != (m,):
        raise ValueError("sigma of the wrong length")
    if not _np.all(_np.isfinite(s) & (s > 0)):
        raise ValueError("sigma not positive")
    if (x0 is None) != (sigma0 is None):
        raise ValueError("x0 and sigma0 go together")
    A, b = H / s[:, None], z / s
    if x0 is not None:
        x0 = _np.asarray(x0, dtype=float)
        s0 = _np.broadcast_to(_np.asarray(sigma0, dtype=float), (n,)) \\
            if _np.ndim(sigma0) == 0 else _np.asarray(sigma0, dtype=float)
        if x0.shape != (n,) or s0.shape != (n,):
            raise ValueError("prior of the wrong length")
        if not _np.all(_np.isfinite(s0) & (s0 > 0)):
            raise ValueError("sigma0 not positive")
        A = _np.vstack([A, _np.diag(1.0 / s0)])
        b = _np.concatenate([b, x0 / s0])
    Q, Rq = _np.linalg.qr(A)
    d = _np.abs(_np.diag(Rq))
    if d.min() <= 1e-13 * d.max():
        raise _np.linalg.LinAlgError("rank deficient")
    x = _sla.solve_triangular(Rq, Q.T @ b)
    Ri = _sla.solve_triangular(Rq, _np.eye(n))
    return x, Ri @ Ri.T


def kalman_update(x, P, z, H, R):
    x = _np.asarray(x, dtype=float)
    P = _np.asarray(P, dtype=float)
    H = _np.atleast_2d(_np.asarray(H, dtype=float))
    z = _np.atleast_1d(_np.asarray(z, dtype=float))
    n = x.shape[0]
    if x.ndim != 1 or P.shape != (n, n) or H.shape != (z.shape[0], n):
        raise ValueError("shapes do not fit")
    for a in (x, P, H, z):
        if not _np.all(_np.isfinite(a)):
            raise ValueError("not finite")
    P = _mat(P, n, "P")
    Rm = _mat(R, z.shape[0], "R")
    S = H @ P @ H.T + Rm
    F = _sla.cho_factor(S, lower=True)
    K = _sla.cho_solve(F, H @ P).T
    I_KH = _np.eye(n) - K @ H
    Pp = I_KH @ P @ I_KH.T + K @ Rm @ K.T
    return x + K @ (z - H @ x), Pp
'''

#: lstsq on the whitened stack for both; covariance from the QR factor; a plain Kalman form.
LSTSQ = _PREP + '''

def _stack(H, z, R, x0, P0):
    H, z = _hz(H, z)
    m, n = H.shape
    Rm = _mat(R, m, "R")
    if Rm is not None:
        L = _np.linalg.cholesky(Rm)
        H, z = _sla.solve_triangular(L, H, lower=True), _sla.solve_triangular(L, z, lower=True)
    if (x0 is None) != (P0 is None):
        raise ValueError("x0 needs P0")
    if x0 is not None:
        x0 = _np.asarray(x0, dtype=float)
        if x0.shape != (n,):
            raise ValueError("x0")
        L0 = _np.linalg.cholesky(_mat(P0, n, "P0"))
        H = _np.vstack([H, _sla.solve_triangular(L0, _np.eye(n), lower=True)])
        z = _np.concatenate([z, _sla.solve_triangular(L0, x0, lower=True)])
    return H, z


def _solve_stack(A, b):
    n = A.shape[1]
    x, _, rank, sv = _np.linalg.lstsq(A, b, rcond=None)
    if rank < n or sv[-1] <= 1e-12 * sv[0]:
        raise _np.linalg.LinAlgError("rank deficient")
    Rq = _np.linalg.qr(A, mode="r")
    Ri = _sla.solve_triangular(Rq, _np.eye(n))
    return x, Ri @ Ri.T


def wls(H, z, R=None, x0=None, P0=None):
    return _solve_stack(*_stack(H, z, R, x0, P0))


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    Hh, zz = _hz(H, z)
    m, n = Hh.shape
    sig = _np.asarray(sigma, dtype=float)
    if sig.ndim not in (0, 1) or (sig.ndim == 1 and sig.shape != (m,)):
        raise ValueError("sigma")
    if not _np.all(_np.isfinite(sig)) or _np.any(sig <= 0):
        raise ValueError("sigma must be positive")
    if (x0 is None) != (sigma0 is None):
        raise ValueError("x0 needs sigma0")
    P0 = None
    if sigma0 is not None:
        s0 = _np.asarray(sigma0, dtype=float)
        if s0.ndim not in (0, 1) or (s0.ndim == 1 and s0.shape != (n,)):
            raise ValueError("sigma0")
        if not _np.all(_np.isfinite(s0)) or _np.any(s0 <= 0):
            raise ValueError("sigma0 must be positive")
        if _np.asarray(x0).shape != (n,):
            raise ValueError("x0")
        P0 = _np.broadcast_to(s0 ** 2, (n,)).copy()
    return _solve_stack(*_stack(Hh, zz, _np.broadcast_to(sig ** 2, (m,)).copy(), x0, P0))


def kalman_update(x, P, z, H, R):
    x = _np.asarray(x, dtype=float)
    P = _np.asarray(P, dtype=float)
    H = _np.asarray(H, dtype=float)
    z = _np.asarray(z, dtype=float)
    if x.ndim != 1 or P.shape != (x.size, x.size) or H.ndim != 2 \\
            or H.shape != (z.size, x.size) or z.ndim != 1:
        raise ValueError("shapes")
    if not all(_np.all(_np.isfinite(a)) for a in (x, P, H, z)):
        raise ValueError("finite")
    P = _mat(P, x.size, "P")
    Rm = _mat(R, z.size, "R")
    _np.linalg.cholesky(Rm)
    S = H @ P @ H.T + Rm
    Ls = _np.linalg.cholesky(S)
    G = _sla.solve_triangular(Ls, H @ P, lower=True)          # Ls^-1 H P
    K = _sla.solve_triangular(Ls, G, lower=True, trans="T").T
    Pp = P - G.T @ G
    Pp = 0.5 * (Pp + Pp.T)
    return x + K @ (z - H @ x), Pp
'''

#: eigh-free, but information form with cho_factor and the Joseph form left unsymmetrised.
CHO_JOSEPH = '''
import numpy as _np
from scipy.linalg import cho_factor as _cf, cho_solve as _cs

_right_wls = wls


def kalman_update(x, P, z, H, R):
    x = _np.asarray(x, dtype=float)
    P = _np.asarray(P, dtype=float)
    z = _np.asarray(z, dtype=float)
    H = _np.asarray(H, dtype=float)
    n, m = x.shape[0] if x.ndim == 1 else -1, z.shape[0] if z.ndim == 1 else -1
    if n < 0 or m < 0 or P.shape != (n, n) or H.shape != (m, n):
        raise ValueError("shapes")
    if not (_np.isfinite(x).all() and _np.isfinite(P).all() and _np.isfinite(z).all()
            and _np.isfinite(H).all()):
        raise ValueError("finite")
    if _np.abs(P - P.T).max() > 1e-10 * _np.abs(_np.diag(P)).max():
        raise _np.linalg.LinAlgError("P not symmetric")
    Rm = _np.asarray(R, dtype=float)
    Rm = Rm * _np.eye(m) if Rm.ndim == 0 else (_np.diag(Rm) if Rm.ndim == 1 else Rm)
    _np.linalg.cholesky(Rm)
    S = H @ P @ H.T + Rm
    K = _cs(_cf(S), H @ P).T
    A = _np.eye(n) - K @ H
    return x + K @ (z - H @ x), A @ P @ A.T + K @ Rm @ K.T      # literal Joseph form
'''

#: QR by Householder from scipy (economic), eigen-free; everything else the reference.
SCIPY_QR = '''
import numpy as _np
import scipy.linalg as _sla


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H = _np.asarray(H, dtype=float)
    H = H.reshape(-1, 1) if H.ndim == 1 else H
    z = _np.asarray(z, dtype=float)
    if (x0 is None) ^ (sigma0 is None):
        raise ValueError("x0 and sigma0 together")
    if H.ndim != 2 or z.shape != (H.shape[0],):
        raise ValueError("shapes")
    m, n = H.shape
    w = 1.0 / _np.broadcast_to(_np.asarray(sigma, dtype=float), (m,)) \\
        if _np.ndim(sigma) in (0, 1) and _np.size(sigma) in (1, m) else None
    if w is None or not _np.all(_np.isfinite(w)) or not _np.all(w > 0) or _np.ndim(sigma) > 1 \\
            or (_np.ndim(sigma) == 1 and _np.size(sigma) != m):
        raise ValueError("sigma")
    rows, rhs = [H * w[:, None]], [z * w]
    if x0 is not None:
        x0 = _np.asarray(x0, dtype=float)
        if x0.shape != (n,) or _np.ndim(sigma0) > 1 or _np.size(sigma0) not in (1, n):
            raise ValueError("prior")
        w0 = 1.0 / _np.broadcast_to(_np.asarray(sigma0, dtype=float), (n,))
        if not (_np.all(_np.isfinite(w0)) and _np.all(w0 > 0)):
            raise ValueError("sigma0")
        rows.append(_np.diag(w0))
        rhs.append(x0 * w0)
    A, b = _np.vstack(rows), _np.concatenate(rhs)
    if not (_np.all(_np.isfinite(A)) and _np.all(_np.isfinite(b))):
        raise ValueError("finite")
    Q, T = _sla.qr(A, mode="economic")
    d = _np.abs(_np.diag(T))
    if d.size < n or d.min() <= 1e-12 * d.max():
        raise _np.linalg.LinAlgError("rank deficient")
    x = _sla.solve_triangular(T, Q.T @ b)
    Ti = _sla.solve_triangular(T, _np.eye(n))
    return x, Ti @ Ti.T
'''

CORRECT = {
    "solve_pos": SOLVE_POS,
    "lstsq": LSTSQ,
    "cho_joseph": CHO_JOSEPH,
    "scipy_qr": SCIPY_QR,
}

WRONG = {
    "missing_kalman": '''
def kalman_update(x, P, z, H, R):
    raise NotImplementedError("kalman_update is not written yet")
''',
    # the prior ignored in wls (x0, P0 accepted, never used)
    "no_prior_in_wls": '''
_right_wls = wls


def wls(H, z, R=None, x0=None, P0=None):
    return _right_wls(H, z, R)
''',
    # the upper Cholesky factor of R used as if lower, in wls
    "upper_factor_of_R": '''
import numpy as _np
import scipy.linalg as _sla

_right_wls = wls


def wls(H, z, R=None, x0=None, P0=None):
    if R is None or _np.ndim(R) < 2:
        return _right_wls(H, z, R, x0, P0)
    Rm = _np.asarray(R, dtype=float)
    U = _np.linalg.cholesky(Rm).T                     # R = U^T U, used as R = U U^T
    Hw = _sla.solve_triangular(U, _np.asarray(H, dtype=float), lower=False)
    zw = _sla.solve_triangular(U, _np.asarray(z, dtype=float), lower=False)
    return _right_wls(Hw, zw, None, x0, P0)
''',
    # the normal equations in wls_sqrt (forms H^T H: loses digits at kappa 1e8)
    "normal_equations_sqrt": '''
import numpy as _np
import scipy.linalg as _sla

_right_sqrt = wls_sqrt


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    x_, P_ = _right_sqrt(H, z, sigma, x0, sigma0)     # validation and covariance
    H = _np.asarray(H, dtype=float)
    H = H.reshape(-1, 1) if H.ndim == 1 else H
    s = _np.broadcast_to(_np.asarray(sigma, dtype=float), (H.shape[0],))
    A, b = H / s[:, None], _np.asarray(z, dtype=float) / s
    Lam, eta = A.T @ A, A.T @ b
    if x0 is not None:
        w0 = 1.0 / _np.broadcast_to(_np.asarray(sigma0, dtype=float), (H.shape[1],)) ** 2
        Lam, eta = Lam + _np.diag(w0), eta + w0 * _np.asarray(x0, dtype=float)
    return _sla.cho_solve(_sla.cho_factor(Lam), eta), P_
''',
    # lists instead of arrays from wls (right numbers)
    "lists_from_wls": '''
_right_wls = wls


def wls(H, z, R=None, x0=None, P0=None):
    x, P = _right_wls(H, z, R, x0, P0)
    return x.tolist(), P.tolist()
''',
    # an explicit inverse for kalman's gain (right numbers)
    "inverse_in_kalman": '''
import numpy as _np


def kalman_update(x, P, z, H, R):
    x, P, z, H = (_np.asarray(a, dtype=float) for a in (x, P, z, H))
    if P.shape != (x.size, x.size) or H.shape != (z.size, x.size):
        raise ValueError("shapes")
    Rm = _np.asarray(R, dtype=float)
    Rm = Rm * _np.eye(z.size) if Rm.ndim == 0 else (_np.diag(Rm) if Rm.ndim == 1 else Rm)
    S = H @ P @ H.T + Rm
    K = P @ H.T @ _np.linalg.inv(S)
    A = _np.eye(x.size) - K @ H
    Pp = A @ P @ A.T + K @ Rm @ K.T
    return x + K @ (z - H @ x), 0.5 * (Pp + Pp.T)
''',
    # no rank check in wls: a tiny pivot is divided through instead of raising
    "no_rank_check": '''
import numpy as _np

_right_wls = wls


def wls(H, z, R=None, x0=None, P0=None):
    try:
        return _right_wls(H, z, R, x0, P0)
    except _np.linalg.LinAlgError:
        n = _np.atleast_2d(_np.asarray(H, dtype=float)).shape[1]
        return _np.zeros(n), _np.eye(n)
''',
    # kalman_update with the simple form P - K H P (right to rounding, but not symmetric
    # and it can go indefinite); numbers agree with the reference to 1e-8
    "kalman_no_shape_check": '''
import numpy as _np

_right_kalman = kalman_update


def kalman_update(x, P, z, H, R):
    x = _np.asarray(x, dtype=float)
    P = _np.asarray(P, dtype=float)
    n = x.size
    P = P[:n, :n]                                   # a P of the wrong size is cut to fit
    return _right_kalman(x, P, z, H, R)
''',
}

# kalman_update accepting only an (m, m) R (the scalar and (m,) forms it documents raise)
WRONG["kalman_matrix_R_only"] = '''
import numpy as _np

_any_R_kalman = kalman_update


def kalman_update(x, P, z, H, R):
    if _np.ndim(R) != 2:
        raise ValueError("R must be an (m, m) matrix")
    return _any_R_kalman(x, P, z, H, R)
'''

# wls_sqrt silently dropping a prior given half (x0 without sigma0 or the reverse)
WRONG["sqrt_half_prior_ignored"] = '''
_whole_prior_sqrt = wls_sqrt


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    if x0 is None or sigma0 is None:
        return _whole_prior_sqrt(H, z, sigma)
    return _whole_prior_sqrt(H, z, sigma, x0=x0, sigma0=sigma0)
'''

# kalman_update with the right mean and P = 0: symmetric, and wrong (issue 27 item 20)
WRONG["kalman_zero_P"] = '''
import numpy as _np

_right_P_kalman = kalman_update


def kalman_update(x, P, z, H, R):
    x_post, P_post = _right_P_kalman(x, P, z, H, R)
    return x_post, _np.zeros_like(P_post)
'''

#: Whole packages written from the stub alone: folders of fairness_pkgs/wls_lab/.
WHOLE: list[str] = ["cho_info", "lstsq_rank", "qr_split", "solve_warn"]

#: Partly-wrong submissions derived from a whole package: name -> (package, patches).
WHOLE_WRONG: dict[str, tuple[str, str | dict[str, str]]] = {
    # the stub as handed out: the control score for a submission with no estimator
    "stub_control": ("stub_control", {}),
    # no estimator, the lesson's answers typed in (fairness_pkgs/wls_lab/typed_in): it must
    # score no more than stub_control (issue 27 item 12; test_fairness checks)
    "typed_in_answers": ("typed_in", {}),
}

#: Correct variants of a whole package: name -> (package, patches).
WHOLE_PATCHED: dict[str, tuple[str, str | dict[str, str]]] = {}

#: Correct submissions the grader still marks down (see fairness_irls.KNOWN_BUGS).
KNOWN_BUGS: dict[str, tuple[str, str | dict[str, str]]] = {}
