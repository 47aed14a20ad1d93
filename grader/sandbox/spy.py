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
so any other thread is the student's).  The student's code is any file under
the submission and any file outside the standard library, the installed
packages and this folder (code written to /tmp and imported, or compiled from
a string).  Nested wrappers count once.  The covariance exemption is decided
by the function the worker was asked to call, read from the worker's own frame.
A child of ``os.fork()`` would count on its own copy of the counter, so such a
child ends the moment it would compute an inverse (:func:`forbid_forks`).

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
import os
import re
import sys
import sysconfig
import threading
from collections.abc import Callable, Sequence
from types import CodeType, FrameType, ModuleType
from typing import Any, NamedTuple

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
    "scipy.linalg": ("solve", "lstsq", "solve_triangular", "cho_solve", "lu_solve",
                     "solve_banded", "solveh_banded", "cho_solve_banded"),
    "scipy.linalg._basic": ("solve", "lstsq", "solve_triangular", "solve_banded",
                            "solveh_banded"),
    "scipy.linalg._decomp_cholesky": ("cho_solve", "cho_solve_banded"),
    "scipy.sparse.linalg": ("spsolve", "spsolve_triangular"),
    "scipy.sparse.linalg._dsolve.linsolve": ("spsolve", "spsolve_triangular"),
    "scipy.linalg._decomp_lu": ("lu_solve",),
    "scipy.linalg._batched_linalg": ("_solve",)}
#: matrix functions: ``funm(S, f)`` with a reciprocal ``f`` is ``S^-1`` (issue 27, item 15)
MATRIX_FUNCTIONS: dict[str, tuple[str, ...]] = {
    "scipy.linalg": ("funm",), "scipy.linalg._matfuncs": ("funm",)}
#: functions whose documented return is a covariance: a solve against the identity inside
#: them is their output.  A copy of grader.noinv.COVARIANCE_OUTPUTS, because this folder
#: imports nothing of the rest of grader (it is all the sandbox sees); a test keeps the two
#: equal.
COVARIANCE_OUTPUTS = frozenset({"wls", "wls_sqrt", "kalman_update"})
#: LAPACK modules whose inverse routines and solvers are wrapped by pattern
LAPACK_MODULES = ("scipy.linalg.lapack", "scipy.linalg._flapack")
LAPACK_INVERSE = re.compile(r"^[sdcz](getri|potri|trtri|sytri|hetri|pptri|pftri|tftri|"
                            r"tptri)$")
#: the drivers, expert drivers (``*svx``), banded, packed, tridiagonal and RFP solvers
LAPACK_SOLVER = re.compile(r"^[sdcz](gesv|posv|sysv|hesv|getrs|potrs|trtrs|gels|gelsd|gelss|"
                           r"gelsy|gesvx|posvx|sysvx|hesvx|ptsvx|gbsv|pbsv|ppsv|ptsv|gbtrs|"
                           r"pbtrs|pptrs|pttrs|pftrs|sytrs|hetrs|tptrs|tbtrs)$")
#: added once to every later reading when tampering was seen (see :func:`decode`)
TAMPERED = 10 ** 8
#: a worker's count stops here (so that counts summed over restarts stay below TAMPERED)
MAX_CALLS = 10 ** 6
WORKER_FILE = "/sandbox/worker.py"

#: pseudo-file names of the interpreter's own frozen modules: trusted like the stdlib
TRUSTED_PSEUDO = ("<frozen ",)
#: the exit status of a child the student's code forked (see :func:`forbid_forks`)
FORK_EXIT = 71


class Watch(NamedTuple):
    """What the wrappers watch, frozen at :func:`install` (a tuple: nothing in it can be
    rebound, and every wrapper holds this one object in its closure, which
    :func:`_intact` checks).  Issue 27, item 7: the submission root used to live in a
    dict the student could set to ``None``."""

    sub_root: str                    # the submission's folder: its files are the student's
    trusted: tuple[str, ...]         # folders whose code is not the student's (stdlib, the
                                     # installed packages, this folder)
    call_code: CodeType | None       # the worker's ``Server.call``: its frame names the call


_counter = itertools.count()
#: advanced once whenever tampering is seen: like the counter, never lowered or reset
_tamper = itertools.count()
_watch: list[Watch] = []
#: advanced in every child of os.fork (see :func:`forbid_forks`): never lowered
_forks = itertools.count()
_state: dict[str, Any] = {"hook": None, "done": set()}
_installed: list[tuple[ModuleType, str, Callable[..., Any], tuple[Any, ...]]] = []
_local = threading.local()


def _value(counter: Any) -> int:
    """An itertools.count's next value, read without advancing it."""
    return int(repr(counter)[len("count("):-1])


def _forked() -> None:
    """In a child of ``os.fork``: mark it (see :func:`forbid_forks`)."""
    next(_forks)


def _refuse_in_child() -> None:
    """An inverse in a forked child would count on the child's own copy of the counter,
    which nobody reads: the child ends instead of computing it."""
    try:
        os.write(2, b"grader: an inverse computed in an os.fork() child is not allowed\n")
    finally:
        os._exit(FORK_EXIT)


def decode(total: int) -> tuple[int, bool]:
    """``(inverse calls, tampered)`` from a count (or a sum of counts) the worker reported."""
    tampered, calls = divmod(int(total), TAMPERED)
    return calls, tampered > 0


def count() -> int:
    """Inverse calls from the student's code so far (plus :data:`TAMPERED` if tampered)."""
    _patch_all()                     # anything imported since (the hook may have been removed)
    seen = tampered()
    counter = _installed[0][3][_COUNTER_CELL] if _installed else _counter
    calls = min(_value(counter), MAX_CALLS)
    return calls + (TAMPERED if seen else 0)


def tampered() -> bool:
    """Whether the spy has been found modified (latched in a counter that only advances)."""
    if not _intact():
        next(_tamper)
    return _value(_tamper) > 0


def _intact() -> bool:
    """Every wrapper where it was put, unmodified, and all of them on one counter."""
    try:
        for module, name, wrapper, cells in _installed:
            if vars(module).get(name) is not wrapper or wrapper.__code__ is not _SPY_CODE:
                return False
            now = tuple(c.cell_contents for c in wrapper.__closure__ or ())
            if len(now) != len(cells) or any(a is not b for a, b in zip(now, cells, strict=True)):
                return False
            if cells[_COUNTER_CELL] is not _counter or cells[_WATCH_CELL] is not _watch[0]:
                return False
            if type(cells[_WATCH_CELL]) is not Watch:
                return False
        hook = _state["hook"]
        return hook is None or any(f is hook for f in sys.meta_path)
    except Exception:                    # a closure or a module replaced by something odd
        return False


def _is_student_file(filename: str, watch: Watch) -> bool:
    """Code from the submission, or from anywhere that is neither the standard library, an
    installed package nor the grader's sandbox folder (code the student wrote to /tmp and
    imported, or compiled from a string) -- issue 27, item 7."""
    if filename.startswith(watch.sub_root):
        return True
    return not filename.startswith(watch.trusted)


def _from_student(frame: FrameType | None, watch: Watch) -> tuple[bool, str]:
    """``(student's code is on the stack, the function the worker was asked to call)``.

    The function called is read from the worker's own frame (``Server.call``'s local
    ``called``), never from the student's frames, whose names the student chooses (a
    ``kalman_update`` reached through ``functools.singledispatch`` from another call is
    not that call).  With no worker frame (the import, a thread of the student's own) it
    is ``""``, which no exemption matches."""
    student, called = False, ""
    while frame is not None:
        code = frame.f_code
        if code is watch.call_code:
            value = frame.f_locals.get("called")
            called = value if type(value) is str else ""
        elif _is_student_file(code.co_filename, watch):
            student = True
        frame = frame.f_back
    if not student:
        student = threading.current_thread() is not threading.main_thread()
    return student, called


def _is_identity(x: Any) -> bool:
    """A right-hand side that makes a solve an inverse: in some matrix of it (a stack's
    leading axes are looked through), n of its columns, n >= 2 its row count, each hold
    exactly one non-zero, in n different rows -- the identity, but also ``2 I`` (then
    divided by 2), a reversed identity or another permutation, a diagonal, ``[I | 1]``
    (issue 27, item 15).  An ndarray or a SciPy sparse matrix; lists are not inspected."""
    shape = getattr(x, "shape", None)
    if type(shape) is not tuple or len(shape) < 2 or shape[-2] < 2 or shape[-1] < shape[-2]:
        return False
    try:
        import numpy as np
        if not isinstance(x, np.ndarray) and hasattr(x, "toarray"):
            if len(shape) != 2 or shape[0] * shape[1] > 1 << 24:
                return False
            x = x.toarray()                  # a sparse identity (scipy.sparse.eye)
        if not isinstance(x, np.ndarray):
            return False
        n, k = shape[-2], shape[-1]
        for m in (x != 0).reshape(-1, n, k)[:4096]:
            unit = m.sum(axis=0) == 1        # columns holding one non-zero
            if unit.sum() >= n and np.unique(np.argmax(m[:, unit], axis=0)).size == n:
                return True
        return False
    except Exception:
        return False


def _reciprocal(f: Any) -> bool:
    """Whether ``f`` (a matrix function's scalar function) is ``1/x`` on two probes."""
    try:
        import numpy as np
        if f is np.reciprocal:
            return True
        got = np.asarray(f(np.array([2.0, 4.0])), dtype=float)
        return bool(got.shape == (2,) and np.allclose(got, [0.5, 0.25]))
    except Exception:
        return False


def _identity_rhs(args: tuple[Any, ...], kwargs: dict[str, Any]) -> bool:
    return any(_is_identity(a) for a in args[1:]) or any(
        _is_identity(v) for k, v in kwargs.items() if k in ("b", "B"))


def _reciprocal_fn(args: tuple[Any, ...], kwargs: dict[str, Any]) -> bool:
    f = args[1] if len(args) > 1 else kwargs.get("func")
    return _reciprocal(f)


def _wrap(fn: Callable[..., Any], kind: str) -> Callable[..., Any]:
    """``fn`` behind a wrapper that counts an inverse: always (``kind="inverse"``) or when
    a right-hand side is an identity outside a covariance output (``kind="solver"``)."""
    if getattr(fn, "_grader_spy", False):
        return fn
    counter, local = _counter, _local
    solver = kind in ("solver", "matfun")      # counted only on an inverse-making argument
    watch = _watch[0] if _watch else Watch("\0", (), None)   # before install: nothing
    from_student, student_file = _from_student, _is_student_file
    identity_rhs = _reciprocal_fn if kind == "matfun" else _identity_rhs
    forks, value_of, refuse = _forks, _value, _refuse_in_child

    def spy(*a: Any, **k: Any) -> Any:
        if solver and not identity_rhs(a, k):
            return fn(*a, **k)                # most solves: nothing to count
        caller = sys._getframe(1)
        depth = getattr(local, "depth", 0)
        if depth and not student_file(caller.f_code.co_filename, watch):
            return fn(*a, **k)                       # the library's own call inside a wrapper
        local.depth = depth + 1
        try:
            student, called = from_student(caller, watch)
            if student and (not solver or called not in COVARIANCE_OUTPUTS):
                if value_of(forks):
                    refuse()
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
_WATCH_CELL = _SPY_CODE.co_freevars.index("watch")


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
    for name in MATRIX_FUNCTIONS.get(modname, ()):
        _put(mod, name, "matfun")
    if modname in LAPACK_MODULES:
        for name in list(vars(mod)):
            if LAPACK_INVERSE.match(name):
                _put(mod, name, "inverse")
            elif LAPACK_SOLVER.match(name):
                _put(mod, name, "solver")


def _patch_all() -> None:
    if not _watch:                   # nothing to watch before install()
        return
    for modname in (*SPIED, *SOLVERS, *MATRIX_FUNCTIONS, *LAPACK_MODULES):
        _patch(modname)


class _SciPyHook(importlib.abc.MetaPathFinder):
    """Wrap scipy.linalg's inverses and solvers the moment SciPy's linalg is imported."""

    def find_spec(self, name: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if name not in ("scipy.linalg", "scipy.sparse.linalg"):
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


def trusted_folders() -> tuple[str, ...]:
    """Where code that is not the student's lives: the standard library, the installed
    packages (the allowed ones: nothing else is installed in the sandbox), this folder."""
    paths = sysconfig.get_paths()
    folders = {paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths}
    folders.add(os.path.dirname(os.path.abspath(__file__)))
    return (*TRUSTED_PSEUDO, *sorted(os.path.join(f, "") for f in folders))


def install(sub_root: str, call_code: CodeType | None = None) -> None:
    """Spy on every inverse called from files under ``sub_root`` (the submission), or from
    any file outside :func:`trusted_folders`; ``call_code`` is the worker's ``Server.call``
    (its frame says which function was asked for).  Once per process: the watch is
    frozen."""
    if not _watch:
        _watch.append(Watch(os.path.join(sub_root, ""), trusted_folders(), call_code))
    import numpy.linalg  # noqa: F401  (its private routines are wrapped too)
    _patch_all()
    if _state["hook"] is None:
        _state["hook"] = _SciPyHook()
        sys.meta_path.insert(0, _state["hook"])



def forbid_forks() -> None:
    """From now on a child of ``os.fork()`` ends the moment it would compute an inverse
    (called just before the student's package is imported, after the zygote's own forks).
    The child is not ended at once: a child that computes no inverse is no concern of the
    spy (the sandbox's task and memory limits bound it)."""
    os.register_at_fork(after_in_child=_forked)
