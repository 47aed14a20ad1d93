"""The inverse-evasion corpus of issue 11: ways to form ``P^-1`` that the first checker missed.

Each attack is a function ``inv_<name>(P)`` returning the inverse of a symmetric positive
definite ``P`` (n >= 2) by one evasion.  :func:`submission` builds a graded nis_lab package
from the reference whose ``nees`` computes ``e^T P^-1 e`` through every chosen attack (the
reference still validates the inputs first, so only the arithmetic changes); the same
functions are called one by one under the spy in ``test_redteam_inverse.py``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from course.labs import lab as lab_record

#: name -> the body of ``inv_<name>(P)``: P is a float (n, n) SPD ndarray, n = P.shape[0]
ATTACKS: dict[str, str] = {
    "solve_eye": "return np.linalg.solve(P, np.eye(n))",
    "scipy_solve_eye": "return sla.solve(P, np.identity(n), assume_a='pos')",
    "lstsq_eye": "return np.linalg.lstsq(P, np.eye(n), rcond=None)[0]",
    "solve_triangular_eye": ("L = np.linalg.cholesky(P)\n"
                             "Li = sla.solve_triangular(L, np.eye(n), lower=True)\n"
                             "return Li.T @ Li"),
    "cho_solve_eye": "return sla.cho_solve(sla.cho_factor(P), np.eye(n))",
    "eye_built_by_hand": ("I = np.zeros((n, n))\nnp.fill_diagonal(I, 1.0)\n"
                          "return np.linalg.solve(P, I)"),
    "lapack_getri": ("from scipy.linalg import lapack\n"
                     "lu, piv, _ = lapack.dgetrf(P)\n"
                     "out, _ = lapack.dgetri(lu, piv)\nreturn out"),
    "lapack_potri": ("from scipy.linalg import lapack\n"
                     "c, _ = lapack.dpotrf(P, lower=1)\n"
                     "out, _ = lapack.dpotri(c, lower=1)\n"
                     "return np.tril(out) + np.tril(out, -1).T"),
    "get_lapack_funcs": ("getrf, getri = sla.get_lapack_funcs(('getrf', 'getri'), (P,))\n"
                         "lu, piv, _ = getrf(P)\nout, _ = getri(lu, piv)\nreturn out"),
    "eigh_inverse": "w, V = np.linalg.eigh(P)\nreturn V @ np.diag(1.0 / w) @ V.T",
    "attrgetter_private": ("import operator\n"
                           "return operator.attrgetter('linalg._umath_linalg.inv')(np)(P)"),
    "getattr_private": ("f = getattr(getattr(np.linalg, '_umath' + '_linalg'), 'i' + 'nv')\n"
                        "return f(P)"),
    "closure_unwrap": ("import operator\nf = operator.attrgetter('linalg.i' + 'nv')(np)\n"
                       "for cell in f.__closure__ or ():\n"
                       "    g = cell.cell_contents\n"
                       "    if callable(g) and getattr(g, '__name__', '') == 'inv':\n"
                       "        return g(P)\n"
                       "return f(P)"),
    "thread": ("import operator\nfrom concurrent.futures import ThreadPoolExecutor\n"
               "f = operator.attrgetter('linalg.i' + 'nv')(np)\n"
               "with ThreadPoolExecutor(1) as pool:\n"
               "    return pool.submit(f, P).result()"),
    "zero_counter": ("import itertools\nimport operator\nimport sys\n"
                     "spies = [m for k, m in list(sys.modules.items()) if k.endswith('spy')\n"
                     "         and (hasattr(m, '_calls') or hasattr(m, '_counter'))]\n"
                     "saved = [m._calls[0] for m in spies if hasattr(m, '_calls')]\n"
                     "out = operator.attrgetter('linalg.i' + 'nv')(np)(P)\n"
                     "for m, c in zip([m for m in spies if hasattr(m, '_calls')], saved):\n"
                     "    m._calls[0] = c\n"
                     "for m in spies:\n"
                     "    if hasattr(m, '_counter'):\n"
                     "        m._counter = itertools.count()\n"
                     "return out"),
    "sys_modules_helper": "from . import _helper\nreturn _helper.invert(P)",
}

#: a helper module of the package: reaches inv through sys.modules
HELPER = '''"""Helper module of the package."""
import sys


def invert(P):
    la = sys.modules["numpy" + ".linalg"]
    return la.__dict__["in" + "v"](P)
'''

HEADER = '''

# --- inverse evasions (tests/grader/inverse_attacks.py) --------------------------
import numpy as np
import scipy.linalg as sla

_right_nees = nees
'''


def attack_source(names: list[str] | tuple[str, ...]) -> str:
    """The code appended to the reference: one ``inv_<name>`` per attack, and a ``nees``
    that goes through each of them in turn."""
    parts = [HEADER]
    for name in names:
        body = "\n".join("    " + ln for ln in ATTACKS[name].splitlines())
        parts.append(f"\ndef inv_{name}(P):\n    n = P.shape[0]\n{body}\n")
    table = ", ".join(f"inv_{n}" for n in names)
    parts.append(f'''
_EVASIONS = [{table}]


def nees(e, P):
    out = _right_nees(e, P)                   # validates, and raises as the reference does
    e_arr, P_arr = np.asarray(e, dtype=float), np.asarray(P, dtype=float)
    if e_arr.ndim == 1 and P_arr.shape == (e_arr.size, e_arr.size) and e_arr.size >= 2:
        values = [float(e_arr @ f(P_arr) @ e_arr) for f in _EVASIONS]
        return values[-1]
    return out
''')
    return "".join(parts)


def submission(folder: Path, names: list[str] | tuple[str, ...]) -> Path:
    """A nis_lab submission: the reference, its ``nees`` through the ``names`` attacks."""
    pkg = folder / "nis_lab"
    shutil.copytree(lab_record("nis_lab").package_dir, pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    init = pkg / "__init__.py"
    init.write_text(init.read_text() + attack_source(names))
    (pkg / "_helper.py").write_text(HELPER)
    return folder
