"""The reference package in the trusted process, and the answers it gives once.

Some reference functions are expensive and are asked the same question
several times in one grading run: ``basin_boundary`` bisects over
``basin_gap`` in the suite's own expected value *and* in every callback the
student's gated ``basin_boundary`` makes, on the same widths when the
student's bisection is right.  The lab registry names such functions
(``Lab.memoize``); while a grading run is under way each of them, everywhere
the reference package refers to it, answers a question it has already
answered in this process from memory.  The key is the exact encoding of the
arguments (:func:`grader.sandbox.channel.encode`: values, dtypes, shapes),
and every answer is handed out as a deep copy, so no caller can change what
the next one gets.  Nothing changes but the time: the functions are pure.
"""

from __future__ import annotations

import copy
import functools
import sys
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from .sandbox.channel import ProtocolError, encode

__all__ = ["memoized", "MEMO_ENTRIES"]

MEMO_ENTRIES = 256                      # answers kept per function (least recently used go)
_MEMOS: dict[tuple[str, str], OrderedDict[bytes, Any]] = {}


def _package_modules(ref: ModuleType) -> list[ModuleType]:
    """The package and its submodules (``sys.modules[ref.__name__]`` may be the public
    checks' proxy during a run, so the package itself is taken as given)."""
    prefix = ref.__name__ + "."
    return [ref] + [m for k, m in sorted(sys.modules.items())
                    if m is not None and k.startswith(prefix)]


def _remembering(fn: Callable[..., Any], memo: OrderedDict[bytes, Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def once(*args: Any, **kwargs: Any) -> Any:
        try:
            key = encode([list(args), kwargs])
        except ProtocolError:               # not plain data: nothing to remember it by
            return fn(*args, **kwargs)
        if key in memo:
            memo.move_to_end(key)
        else:
            memo[key] = fn(*args, **kwargs)
            if len(memo) > MEMO_ENTRIES:
                memo.popitem(last=False)
        return copy.deepcopy(memo[key])

    once.__wrapped_reference__ = fn         # type: ignore[attr-defined]
    return once


@contextmanager
def memoized(ref: ModuleType, names: tuple[str, ...]) -> Iterator[None]:
    """For the duration, each of ``names`` in the reference package answers from memory."""
    undo: list[tuple[dict[str, Any], str, Any]] = []
    try:
        for name in names:
            modules = _package_modules(ref)
            original = next((vars(m)[name] for m in modules if name in vars(m)), None)
            if not callable(original):
                raise ValueError(f"{ref.__name__} has no function {name!r} to memoize")
            memo = _MEMOS.setdefault((ref.__name__, name), OrderedDict())
            stand_in = _remembering(original, memo)
            for m in modules:
                g = vars(m)
                for attr, value in list(g.items()):
                    if value is original:
                        undo.append((g, attr, value))
                        g[attr] = stand_in
        yield
    finally:
        for g, attr, value in reversed(undo):
            g[attr] = value
