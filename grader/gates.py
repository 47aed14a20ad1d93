"""Which reference callbacks a gated call may make: the reference is never an oracle.

A gated call (``student.gated("nis").rolling_nis(Y, S)``) lets the student's
code ask the reference for the value of a declared dependency, so that a bug
in ``nis`` is not charged again in ``rolling_nis``.  Left open, that channel
would answer *any* question about ``nis`` -- including the inputs of another
hidden test the submission recorded earlier.  :class:`Gate` answers only
the questions the test under way can give rise to:

* the function is one the call declared (``gated(...)`` names, or a
  reference passed by :class:`~grader.harness.FnRef`), never the function
  under test;
* every data argument (one the reference annotates ``ArrayLike``) is *drawn
  from this call*: each number in it is one of the numbers the test passed,
  one the reference already answered in this call, 0 or 1 -- except the data
  a correct caller computes itself (:data:`DERIVED`: the weights of a
  weighted solve, the residuals a kernel is evaluated at), which may hold
  any finite numbers; a parameter (a width, a tolerance) may be any finite
  number, and an integer no larger than the largest size or integer in sight
  or the function's defaults;
* an iteration count (:data:`ITERATION_PARAMETERS`) is at most
  :attr:`grader.limits.Limits.callback_iters`, and no array is larger than
  the largest one the test passed.

A refused callback raises ``RuntimeError`` in the student's code, and its
cost (the reference's time) is charged to the call's deadline and the
submission's budget by :class:`grader.session.Session`.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

__all__ = ["DERIVED", "ITERATION_PARAMETERS", "Refused", "Gate"]

#: per reference function, the parameters a correct caller computes itself
DERIVED: dict[str, frozenset[str]] = {
    # nis_lab: a whiteness test of a sequence whitened by the student's own code
    "whiteness": frozenset({"y"}),
    # irls_lab: weights, residuals, the current estimate and the bisection's width
    "weighted_lstsq": frozenset({"w"}),
    "mad_sigma": frozenset({"r"}),
    "irls": frozenset({"theta0"}),
    "robust_cost": frozenset({"theta"}),
    **{f"{k}_{part}": frozenset({"r"}) for k in ("huber", "cauchy")
       for part in ("rho", "psi", "weight", "dpsi")},
}
#: parameter names that count iterations (capped by Limits.callback_iters)
ITERATION_PARAMETERS = frozenset({"iters", "max_iter", "maxiter", "n_iter", "sweeps"})
#: no reference function is asked about more numbers than this in one argument
MIN_SIZE_CAP = 64


class Refused(Exception):
    """A callback the gate does not answer; the message is shown in the student's code."""


def _numbers(value: Any, out: list[np.ndarray], dims: list[int]) -> None:
    """Every number in ``value`` (arrays, lists, scalars, records) into ``out``; sizes into
    ``dims``."""
    if isinstance(value, (bool, np.bool_, str)) or value is None:
        return
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf":
            out.append(value.astype(np.float64, copy=False).ravel())
            dims.extend(value.shape)
            dims.append(value.size)
        return
    if isinstance(value, (int, float, np.integer, np.floating)):
        out.append(np.array([float(value)]))
        if isinstance(value, (int, np.integer)):
            dims.append(abs(int(value)))
        return
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = [getattr(value, f.name) for f in dataclasses.fields(value)]
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, (list, tuple)):
        dims.append(len(value))
        for v in value:
            _numbers(v, out, dims)


_Shape = tuple[tuple[str, ...], frozenset[str], tuple[int, ...]]
_SIGNATURES: dict[Callable[..., Any], tuple[inspect.Signature, _Shape]] = {}


def _signature(fn: Callable[..., Any]) -> tuple[inspect.Signature, _Shape]:
    """``fn``'s signature, its data parameters (annotated ``ArrayLike``) and its integer
    defaults, worked out once per function (a gated IRLS asks hundreds of times)."""
    if fn not in _SIGNATURES:
        sig = inspect.signature(fn)
        params = tuple(sig.parameters)
        data = frozenset(n for n, p in sig.parameters.items()
                         if "ArrayLike" in str(p.annotation))
        ints = tuple(abs(int(p.default)) for p in sig.parameters.values()
                     if isinstance(p.default, int) and not isinstance(p.default, bool))
        _SIGNATURES[fn] = (sig, (params, data, ints))
    return _SIGNATURES[fn]


class Gate:
    """What one student call may ask the reference (see the module docstring)."""

    def __init__(self, allowed: Iterable[str], given: Any, max_iters: int) -> None:
        self.allowed = frozenset(allowed)
        self.max_iters = int(max_iters)
        arrays: list[np.ndarray] = []
        dims: list[int] = []
        _numbers(given, arrays, dims)
        # the numbers of this call, kept as arrays: sorted into one lookup table only when
        # a callback's data must be checked (every call builds a gate; few ask anything)
        self._seen: list[np.ndarray] = [np.array([0.0, 1.0]), *arrays]
        self._table: np.ndarray | None = None
        self._max_int = max(dims, default=0)
        self._max_size = max(MIN_SIZE_CAP, max((a.size for a in arrays), default=0))
        self.asked = 0

    def learn(self, answer: Any) -> None:
        """An answer the reference gave in this call may be passed back in a later one."""
        arrays: list[np.ndarray] = []
        _numbers(answer, arrays, [])
        if arrays:
            self._seen.extend(arrays)
            self._table = None

    def _known(self, values: np.ndarray) -> bool:
        """Whether every number of ``values`` is one this call has seen (``==``, so -0.0
        is 0.0, as in a set)."""
        # the usual question passes back an input or an answer whole: compare, O(n)
        if any(seen.size == values.size and np.array_equal(seen, values)
               for seen in self._seen):
            return True
        if self._table is None:
            self._table = np.unique(np.concatenate(self._seen))
        wanted = np.unique(values)          # sorted needles: a cache-friendly search
        at = np.searchsorted(self._table, wanted)
        inside = at < self._table.size
        return bool(inside.all() and (self._table[at] == wanted).all())

    # -- the check -------------------------------------------------------------
    def check(self, name: str, fn: Callable[..., Any] | None, args: list[Any],
              kwargs: dict[str, Any]) -> None:
        """Raise :class:`Refused` unless ``fn(*args, **kwargs)`` is a question this call may ask."""
        self.asked += 1
        if fn is None or name not in self.allowed:
            raise Refused(f"callback not allowed: {name} is not gated in this test")
        try:
            sig, (_, data, ints) = _signature(fn)
            bound = sig.bind(*args, **kwargs)
        except (TypeError, ValueError):
            raise Refused(f"callback refused: {name}() does not take these arguments") from None
        free = DERIVED.get(name, frozenset())
        for param, value in bound.arguments.items():
            self._argument(name, param, value, param in data and param not in free, ints)

    def _argument(self, name: str, param: str, value: Any, drawn: bool,
                  defaults: tuple[int, ...]) -> None:
        """One argument: its size, its iteration count, and (``drawn``) where its numbers
        come from."""
        arrays: list[np.ndarray] = []
        dims: list[int] = []
        _numbers(value, arrays, dims)
        what = f"{name}({param}=...)"
        if sum(a.size for a in arrays) > self._max_size:
            raise Refused(f"callback refused: {what} is larger than any input of this test")
        if not all(np.isfinite(a).all() for a in arrays):
            raise Refused(f"callback refused: {what} is not finite")
        if param in ITERATION_PARAMETERS:
            if any(d > self.max_iters for d in dims):
                raise Refused(f"callback refused: {what} asks for more than {self.max_iters} "
                              "iterations")
        elif isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)) \
                and abs(int(value)) > max(self._max_int, *defaults, 1):
            raise Refused(f"callback refused: {what} is out of range for this test")
        if drawn and not all(self._known(a) for a in arrays):
            raise Refused(f"callback refused: {what} is not data of this test")
