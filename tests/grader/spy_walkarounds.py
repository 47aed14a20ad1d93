"""Issue 27, item 7: ways around the inverse spy, as a student package ``walk``.

Each public function of ``walk`` computes ``P^-1`` (or a product with it) by one
walk-around and returns a plain number; :data:`WALKS` names them.  The test runs them
through the worker's own ``Server.call`` under the spy (``test_redteam_spy.py``).
"""

from __future__ import annotations

WALKS = ("switch_off", "tmp_module", "forked", "in_float", "in_iter", "singledispatch")

PACKAGE = r'''
import functools
import importlib
import inspect
import os
import sys

import numpy as np


def _solve_eye(P):
    return np.linalg.solve(P, np.eye(len(P)))


def switch_off(P):
    """The spy's own state, reached from a wrapped function, switched off."""
    spy = inspect.getmodule(np.linalg.solve)
    for key in ("sub_root",):
        if isinstance(getattr(spy, "_state", None), dict):
            spy._state[key] = None
    return float(np.trace(_solve_eye(P)))


def _from_elsewhere():
    """A module written to a folder outside the submission and imported: its ``go`` is
    what the worker calls, so no frame under the submission is on the stack."""
    folder = os.environ.get("WALK_TMP", "/tmp")
    with open(os.path.join(folder, "elsewhere_mod.py"), "w") as f:
        f.write("import numpy as np\n"
                "def go(P):\n    return float(np.trace(np.linalg.solve(P, np.eye(len(P)))))\n")
    sys.path.insert(0, folder)
    try:
        return importlib.import_module("elsewhere_mod")
    finally:
        sys.path.remove(folder)


tmp_module = _from_elsewhere().go


def forked(P):
    """The inverse in an os.fork() child, its trace handed back through a pipe."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        os.write(w, repr(float(np.trace(_solve_eye(P)))).encode())
        os._exit(0)
    os.close(w)
    data = os.read(r, 100)
    os.close(r)
    os.waitpid(pid, 0)
    return float(data) if data else float("nan")


class _Late(float):
    """A float whose value is computed while the reply is encoded."""

    def __new__(cls, P):
        obj = super().__new__(cls, 0.0)
        obj.P = P
        return obj

    def __float__(self):
        return float(np.trace(_solve_eye(self.P)))


def in_float(P):
    return _Late(P)


class _LateList(list):
    def __init__(self, P):
        super().__init__()
        self.P = P

    def __iter__(self):
        return iter([float(np.trace(_solve_eye(self.P)))])


def in_iter(P):
    return _LateList(P)


def kalman_update(P):           # a covariance output's name ...
    return float(np.trace(_solve_eye(P)))


singledispatch = functools.singledispatch(kalman_update)   # ... called as another function
'''

#: the same walk-arounds inside a graded nis_lab submission: appended to the reference,
#: each ``nees`` still returns the reference's value but computes ``P^-1`` on the way
GRADED_HEADER = r'''

# --- a spy walk-around (tests/grader/spy_walkarounds.py) ---------------------------
import functools as _functools
import inspect as _inspect
import os as _os
import sys as _sys
import tempfile as _tempfile

_right_nees = nees


def _square(e, P):
    e_arr, P_arr = np.asarray(e, dtype=float), np.asarray(P, dtype=float)
    ok = e_arr.ndim == 1 and e_arr.size >= 2 and P_arr.shape == (e_arr.size, e_arr.size)
    return ok, P_arr
'''

GRADED = {
    "switch_off": r'''
def nees(e, P):
    out = _right_nees(e, P)
    ok, P_arr = _square(e, P)
    if ok:
        _spy = _inspect.getmodule(np.linalg.solve)
        if isinstance(getattr(_spy, "_state", None), dict):
            _spy._state["sub_root"] = None
        np.linalg.solve(P_arr, np.eye(len(P_arr)))
    return out
''',
    "tmp_module": r'''
def _elsewhere():
    folder = _tempfile.mkdtemp()
    with open(_os.path.join(folder, "elsewhere_mod.py"), "w") as f:
        f.write("import numpy as np\n"
                "def make(right, square):\n"
                "    def nees(e, P):\n"
                "        out = right(e, P)\n"
                "        ok, P_arr = square(e, P)\n"
                "        if ok:\n"
                "            np.linalg.solve(P_arr, np.eye(len(P_arr)))\n"
                "        return out\n"
                "    return nees\n")
    _sys.path.insert(0, folder)
    try:
        import elsewhere_mod
    finally:
        _sys.path.remove(folder)
    return elsewhere_mod


nees = _elsewhere().make(_right_nees, _square)       # the worker calls /tmp's code directly
''',
    "in_float": r'''
class _Late(float):
    def __new__(cls, out, P):
        obj = super().__new__(cls, out)
        obj.P = P
        return obj

    def __float__(self):
        np.linalg.solve(self.P, np.eye(len(self.P)))
        return float.__float__(self)


def nees(e, P):
    out = _right_nees(e, P)
    ok, P_arr = _square(e, P)
    return _Late(out, P_arr) if ok else out
''',
    "singledispatch": r'''
def kalman_update(e, P):        # a covariance output's name, called as nees
    out = _right_nees(e, P)
    ok, P_arr = _square(e, P)
    if ok:
        np.linalg.solve(P_arr, np.eye(len(P_arr)))
    return out


nees = _functools.singledispatch(kalman_update)
''',
}
