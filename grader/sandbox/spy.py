"""The in-sandbox inverse spy: counts the inverses the student's code computes.

Reporting only -- the static reading of the sources on the trusted side
(``grader.noinv``) is the primary check, and a count the worker reports is
believed only as far as a hostile worker can be.  What counts as an inverse
here (each is one count):

* ``inv``/``pinv``/``pinvh`` of NumPy and SciPy, wrapped at the public name
  *and* at the private routine underneath (``numpy.linalg._umath_linalg.inv``,
  ``scipy.linalg._batched_linalg._inv``), so a submission that unwraps the
  public wrapper, or reaches the private module by a string, still arrives at
  a wrapper;
* LAPACK's inverse routines (``?getri``, ``?potri``, ``?trtri``, ``?sytri``,
  ``?hetri``, ``?pptri``) in ``scipy.linalg.lapack`` and ``_flapack``, which is
  also what ``get_lapack_funcs`` hands out;
* a solve (``solve``, ``lstsq``, ``solve_triangular``, ``cho_solve``,
  ``lu_solve`` and the LAPACK solvers under them) whose right-hand side is an
  identity matrix of size 2 or more -- except inside the functions whose
  documented output is a covariance (:data:`COVARIANCE_OUTPUTS`), where that
  inverse *is* the answer.

A call counts when the student's code is anywhere on the stack, or when it
runs in a thread other than the worker's own (the worker is single-threaded,
so any other thread is the student's).  Nested wrappers count once.

The counter is an :class:`itertools.count`, which Python code can advance but
never lower or reset; the spy checks, every time the worker reads it, that
its wrappers are still in place and unmodified and that the counter is the
one they hold.  Tampering of any kind latches :data:`TAMPERED` into every
later reading, which the trusted side reads as a review flag
(:func:`decode`).  SciPy is wrapped the moment ``scipy.linalg`` is imported
(an import hook), so the spy costs nothing for a lab that never imports it.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import itertools
import re
import sys
import threading
from collections.abc import Callable, Sequence
from types import FrameType, ModuleType
from typing import Any

#: module -> its inverse functions (public names and the private routines under them)
SPIED: dict[str, tuple[str, ...]] = {
    "numpy.linalg": ("inv", "pinv"), "numpy.linalg._linalg": ("inv", "pinv"),
    "numpy.linalg._umath_linalg": ("inv",),
    "scipy.linalg": ("inv", "pinv", "pinvh"), "scipy.linalg._basic": ("inv", "pinv", "pinvh"),
    "scipy.linalg._batched_linalg": ("_inv",)}
#: module -> its solvers: an identity right-hand side makes each one an inverse
SOLVERS: dict[str, tuple[str, ...]] = {
    "numpy.linalg": ("solve", "lstsq"), "numpy.linalg._linalg": ("solve", "lstsq"),
    "numpy.linalg._umath_linalg": ("solve", "lstsq"),
    "scipy.linalg": ("solve", "lstsq", "solve_triangular", "cho_solve", "lu_solve"),
    "scipy.linalg._basic": ("solve", "lstsq", "solve_triangular"),
    "scipy.linalg._decomp_cholesky": ("cho_solve",), "scipy.linalg._decomp_lu": ("lu_solve",),
    "scipy.linalg._batched_linalg": ("_solve",)}
#: functions whose documented return is a covariance: a solve against the identity inside
#: them is their output.  A copy of grader.noinv.COVARIANCE_OUTPUTS, because this folder
#: imports nothing of the rest of grader (it is all the sandbox sees); a test keeps the two
#: equal.
COVARIANCE_OUTPUTS = frozenset({"wls", "wls_sqrt", "kalman_update"})
#: LAPACK modules whose inverse routines and solvers are wrapped by pattern
LAPACK_MODULES = ("scipy.linalg.lapack", "scipy.linalg._flapack")
LAPACK_INVERSE = re.compile(r"^[sdcz](getri|potri|trtri|sytri|hetri|pptri)$")
LAPACK_SOLVER = re.compile(r"^[sdcz](gesv|posv|sysv|hesv|getrs|potrs|trtrs|gels|gelsd|gelss|"
                           r"gelsy)$")
#: added once to every later reading when tampering was seen (see :func:`decode`)
TAMPERED = 10 ** 8
#: a worker's count stops here (so that counts summed over restarts stay below TAMPERED)
MAX_CALLS = 10 ** 6
WORKER_FILE = "/sandbox/worker.py"

_counter = itertools.count()
_state: dict[str, Any] = {"sub_root": None, "tampered": False, "hook": None, "done": set()}
_installed: list[tuple[ModuleType, str, Callable[..., Any], tuple[Any, ...]]] = []
_local = threading.local()


def _value(counter: Any) -> int:
    """An itertools.count's next value, read without advancing it."""
    return int(repr(counter)[len("count("):-1])


def decode(total: int) -> tuple[int, bool]:
    """``(inverse calls, tampered)`` from a count (or a sum of counts) the worker reported."""
    tampered, calls = divmod(int(total), TAMPERED)
    return calls, tampered > 0


def count() -> int:
    """Inverse calls from the student's code so far (plus :data:`TAMPERED` if tampered)."""
    _patch_all()                     # anything imported since (the hook may have been removed)
    if not _intact():
        _state["tampered"] = True
    counter = _installed[0][3][_COUNTER_CELL] if _installed else _counter
    calls = min(_value(counter), MAX_CALLS)
    return calls + (TAMPERED if _state["tampered"] else 0)


def tampered() -> bool:
    """Whether the spy has been found modified (latched)."""
    if not _intact():
        _state["tampered"] = True
    return bool(_state["tampered"])


def _intact() -> bool:
    """Every wrapper where it was put, unmodified, and all of them on one counter."""
    try:
        for module, name, wrapper, cells in _installed:
            if vars(module).get(name) is not wrapper or wrapper.__code__ is not _SPY_CODE:
                return False
            now = tuple(c.cell_contents for c in wrapper.__closure__ or ())
            if len(now) != len(cells) or any(a is not b for a, b in zip(now, cells, strict=True)):
                return False
            if cells[_COUNTER_CELL] is not _counter:
                return False
        hook = _state["hook"]
        return hook is None or any(f is hook for f in sys.meta_path)
    except Exception:                    # a closure or a module replaced by something odd
        return False


def _from_student(frame: FrameType | None, sub_root: str) -> tuple[bool, str]:
    """``(student's code is on the stack, the function the worker called)``; in a thread of
    the student's own the second is ``""``."""
    outer: FrameType | None = None
    while frame is not None:
        if frame.f_code.co_filename.startswith(sub_root):
            outer = frame
        frame = frame.f_back
    if outer is None:
        return threading.current_thread() is not threading.main_thread(), ""
    caller = outer.f_back
    if caller is not None and caller.f_code.co_filename.endswith(WORKER_FILE):
        msg = caller.f_locals.get("msg")
        fn = getattr(msg, "fn", None)
        if isinstance(fn, str):
            return True, fn
    return True, outer.f_code.co_name


def _is_identity(x: Any) -> bool:
    """An identity matrix of size 2 or more (an ndarray; lists are not inspected)."""
    shape = getattr(x, "shape", None)
    if type(shape) is not tuple or len(shape) != 2 or shape[0] != shape[1] or shape[0] < 2:
        return False
    try:
        import numpy as np
        if x[0, 0] != 1 or x[0, 1] != 0:
            return False
        return bool(np.array_equal(x, np.eye(shape[0])))
    except Exception:
        return False


def _identity_rhs(args: tuple[Any, ...], kwargs: dict[str, Any]) -> bool:
    return any(_is_identity(a) for a in args[1:]) or any(
        _is_identity(v) for k, v in kwargs.items() if k in ("b", "B"))


def _wrap(fn: Callable[..., Any], kind: str) -> Callable[..., Any]:
    """``fn`` behind a wrapper that counts an inverse: always (``kind="inverse"``) or when
    a right-hand side is an identity outside a covariance output (``kind="solver"``)."""
    if getattr(fn, "_grader_spy", False):
        return fn
    counter, state, local, solver = _counter, _state, _local, kind == "solver"

    def spy(*a: Any, **k: Any) -> Any:
        if state["sub_root"] is None or (solver and not _identity_rhs(a, k)):
            return fn(*a, **k)                # no submission to watch; most solves: nothing
        caller = sys._getframe(1)
        depth = getattr(local, "depth", 0)
        if depth and not caller.f_code.co_filename.startswith(state["sub_root"]):
            return fn(*a, **k)                       # the library's own call inside a wrapper
        local.depth = depth + 1
        try:
            student, called = _from_student(caller, state["sub_root"])
            if student and (not solver or called not in COVARIANCE_OUTPUTS):
                next(counter)
            return fn(*a, **k)
        finally:
            local.depth = depth

    try:                            # the function's own attributes (lstsq.default_lapack_driver)
        spy.__dict__.update(vars(fn))
    except TypeError:               # a builtin or a ufunc: none
        pass
    spy._grader_spy = True          # type: ignore[attr-defined]
    spy.__name__ = getattr(fn, "__name__", "spy")
    spy.__qualname__ = spy.__name__
    spy.__doc__ = getattr(fn, "__doc__", None)
    return spy


_SPY_CODE = _wrap(len, "inverse").__code__
_COUNTER_CELL = _SPY_CODE.co_freevars.index("counter")


def _put(module: ModuleType, name: str, kind: str) -> None:
    current = vars(module).get(name)
    if current is None or getattr(current, "_grader_spy", False):
        return
    wrapper = _wrap(current, kind)
    setattr(module, name, wrapper)
    _installed.append((module, name, wrapper,
                       tuple(c.cell_contents for c in wrapper.__closure__ or ())))


def _patch(modname: str) -> None:
    mod: ModuleType | None = sys.modules.get(modname)
    if mod is None or modname in _state["done"]:
        return
    _state["done"].add(modname)
    for name in SPIED.get(modname, ()):
        _put(mod, name, "inverse")
    for name in SOLVERS.get(modname, ()):
        _put(mod, name, "solver")
    if modname in LAPACK_MODULES:
        for name in list(vars(mod)):
            if LAPACK_INVERSE.match(name):
                _put(mod, name, "inverse")
            elif LAPACK_SOLVER.match(name):
                _put(mod, name, "solver")


def _patch_all() -> None:
    for modname in (*SPIED, *SOLVERS, *LAPACK_MODULES):
        _patch(modname)


class _SciPyHook(importlib.abc.MetaPathFinder):
    """Wrap scipy.linalg's inverses and solvers the moment SciPy's linalg is imported."""

    def find_spec(self, name: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if name != "scipy.linalg":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return spec
        original = spec.loader.exec_module

        def exec_module(module: ModuleType) -> None:
            original(module)
            _patch_all()

        spec.loader.exec_module = exec_module          # type: ignore[method-assign]
        return spec


def install(sub_root: str) -> None:
    """Spy on every inverse called from files under ``sub_root`` (the submission)."""
    _state["sub_root"] = sub_root
    import numpy.linalg  # noqa: F401  (its private routines are wrapped too)
    _patch_all()
    if _state["hook"] is None:
        _state["hook"] = _SciPyHook()
        sys.meta_path.insert(0, _state["hook"])
