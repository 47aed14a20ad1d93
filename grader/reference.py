"""The reference package in the trusted process, and the answers it gives once.

Some reference functions are expensive and are asked the same question
several times: ``basin_boundary`` bisects over ``basin_gap`` in the suite's
own expected value *and* in every callback the student's gated
``basin_boundary`` makes (on the same widths, when the student's bisection is
right), and again for every student.  The lab registry names such functions
(``Lab.memoize``); while a grading run is under way each of them, everywhere
the reference package refers to it, answers a question it has already
answered from memory.  The key is the exact encoding of the arguments
(:func:`grader.sandbox.channel.encode`: values, dtypes, shapes), and every
answer is handed out as a deep copy, so no caller can change what the next
one gets.  Nothing changes but the time: the functions are pure.

The answers are also kept on disk, so a fresh process does not compute them
again: one file per function in the cache folder (``$GRADER_CACHE``, else
``$XDG_CACHE_HOME/uncertainty-course/grader``; ``GRADER_CACHE=off`` keeps
nothing), named for a fingerprint of the reference's sources and of the
Python, NumPy and SciPy that ran them -- change any of them and the old
answers are never read again.  The file holds plain data only (the channel's
encoding; a result record is rebuilt as the reference's own dataclass), so
reading it runs no code.  It lives on the grading host, where no submission
can reach it; at worst a missing or broken file costs the computation.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import os
import sys
import tempfile
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .sandbox.channel import HEADER, ProtocolError, decode, encode

__all__ = ["memoized", "cache_dir", "fingerprint", "MEMO_ENTRIES", "CACHE_ENV"]

MEMO_ENTRIES = 256                      # answers kept per function (least recently used go)
CACHE_ENV = "GRADER_CACHE"


class Memo(OrderedDict[bytes, Any]):
    """One function's answers by argument encoding; ``computed`` counts the misses."""

    computed = 0


_MEMOS: dict[tuple[str, str], Memo] = {}


def _package_modules(ref: ModuleType) -> list[ModuleType]:
    """The package and its submodules (``sys.modules[ref.__name__]`` may be the public
    checks' proxy during a run, so the package itself is taken as given)."""
    prefix = ref.__name__ + "."
    return [ref] + [m for k, m in sorted(sys.modules.items())
                    if m is not None and k.startswith(prefix)]


def _remembering(fn: Callable[..., Any], memo: Memo) -> Callable[..., Any]:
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
            memo.computed += 1
            if len(memo) > MEMO_ENTRIES:
                memo.popitem(last=False)
        return copy.deepcopy(memo[key])

    return once


# --------------------------------------------------------------------------
# on disk
# --------------------------------------------------------------------------

def cache_dir() -> Path | None:
    """The folder the answers are kept in, or None (``GRADER_CACHE=off``, or not writable)."""
    chosen = os.environ.get(CACHE_ENV, "")
    if chosen.lower() == "off":
        return None
    base = Path(chosen) if chosen else (
        Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        / "uncertainty-course" / "grader")
    try:
        base.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return base if os.access(base, os.W_OK) else None


def fingerprint(ref: ModuleType) -> str:
    """A digest of the reference's sources and of the interpreter and libraries running it."""
    h = hashlib.sha256()
    root = Path(ref.__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" not in path.parts:
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    scipy = sys.modules.get("scipy")
    h.update(f"{sys.version}|{np.__version__}|{getattr(scipy, '__version__', '')}".encode())
    return h.hexdigest()[:24]


def _freeze(value: Any) -> Any:
    """Plain data for the channel's encoding; a dataclass becomes a tagged dict of fields."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _freeze(getattr(value, f.name))
                           for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        return {k: _freeze(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_freeze(v) for v in value)
    return value


def _thaw(value: Any, ref: ModuleType) -> Any:
    """The inverse of :func:`_freeze`: only dataclasses of the reference package come back."""
    if isinstance(value, dict):
        if set(value) == {"__dataclass__", "fields"}:
            module, _, qualname = str(value["__dataclass__"]).partition(":")
            cls = getattr(sys.modules.get(module), qualname, None)
            if not (module.split(".")[0] == ref.__name__ and isinstance(cls, type)
                    and dataclasses.is_dataclass(cls)):
                raise ProtocolError(f"not a record of {ref.__name__}: {module}:{qualname}")
            return cls(**{k: _thaw(v, ref) for k, v in value["fields"].items()})
        return {k: _thaw(v, ref) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_thaw(v, ref) for v in value)
    return value


def _cache_file(ref: ModuleType, name: str) -> Path | None:
    """Where ``name``'s answers are kept; None with no cache folder or no sources on disk."""
    folder = cache_dir()
    if folder is None or not getattr(ref, "__file__", None):
        return None
    return folder / f"{ref.__name__}.{name}.{fingerprint(ref)}.bin"


def _load(path: Path, ref: ModuleType) -> Memo:
    memo = Memo()
    try:
        frame = path.read_bytes()
        _, plen, blen = HEADER.unpack(frame[:HEADER.size])
        body = frame[HEADER.size:]
        for key, value in decode(body[:plen], body[plen:plen + blen]):
            memo[key.tobytes()] = _thaw(value, ref)
    except (OSError, ValueError, TypeError, ProtocolError):
        return Memo()                        # missing or unreadable: compute again
    return memo


def _save(path: Path, memo: Memo) -> None:
    try:
        data = encode([[np.frombuffer(k, np.uint8), _freeze(v)] for k, v in memo.items()])
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)               # never a half-written file
    except (OSError, ProtocolError):
        pass                                # not kept: the next run computes them again


# --------------------------------------------------------------------------
# the grading run's view
# --------------------------------------------------------------------------

@contextmanager
def memoized(ref: ModuleType, names: tuple[str, ...]) -> Iterator[None]:
    """For the duration, each of ``names`` in the reference package answers from memory."""
    undo: list[tuple[dict[str, Any], str, Any]] = []
    kept: list[tuple[Memo, Path | None, int]] = []
    try:
        for name in names:
            modules = _package_modules(ref)
            original = next((vars(m)[name] for m in modules if name in vars(m)), None)
            if not callable(original):
                raise ValueError(f"{ref.__name__} has no function {name!r} to memoize")
            path = _cache_file(ref, name)
            memo = _MEMOS.get((ref.__name__, name))
            if memo is None:
                memo = _load(path, ref) if path is not None and path.exists() else Memo()
                _MEMOS[(ref.__name__, name)] = memo
            kept.append((memo, path, memo.computed))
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
        for memo, path, before in kept:
            if path is not None and memo.computed != before:
                _save(path, memo)
