"""The in-sandbox inverse spy: counts calls to an inverse made by the student's code.

Reporting only -- the static reading of the sources on the trusted side
(``grader.noinv``) is the primary check, and a count the worker reports is
believed only as far as a hostile worker can be.  NumPy's inverses are
wrapped when the spy is installed; SciPy's the moment ``scipy.linalg`` is
imported (an import hook), so the spy costs nothing for a lab that never
imports SciPy.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from collections.abc import Callable, Sequence
from types import FrameType, ModuleType
from typing import Any

#: module -> the inverse functions it exposes
SPIED: dict[str, tuple[str, ...]] = {
    "numpy.linalg": ("inv", "pinv"), "numpy.linalg._linalg": ("inv", "pinv"),
    "scipy.linalg": ("inv", "pinv", "pinvh"), "scipy.linalg._basic": ("inv", "pinv", "pinvh")}

_calls = [0]


def count() -> int:
    """Inverse calls from the student's code so far."""
    return _calls[0]


def _from_student(frame: FrameType | None, sub_root: str) -> bool:
    """True when the nearest caller outside numpy/scipy is the student's code."""
    while frame is not None:
        fname = frame.f_code.co_filename
        if fname.startswith(sub_root):
            return True
        if "/numpy/" not in fname and "/scipy/" not in fname:
            return False
        frame = frame.f_back
    return False


def _wrap(fn: Callable[..., Any], sub_root: str) -> Callable[..., Any]:
    if getattr(fn, "_grader_spy", False):
        return fn

    def spy(*a: Any, **k: Any) -> Any:
        if _from_student(sys._getframe(1), sub_root):
            _calls[0] += 1
        return fn(*a, **k)

    spy._grader_spy = True          # type: ignore[attr-defined]
    spy.__name__ = getattr(fn, "__name__", "spy")
    spy.__doc__ = getattr(fn, "__doc__", None)
    return spy


def _patch(modname: str, sub_root: str) -> None:
    mod: ModuleType | None = sys.modules.get(modname)
    if mod is None:
        return
    for name in SPIED[modname]:
        if hasattr(mod, name):
            setattr(mod, name, _wrap(getattr(mod, name), sub_root))


class _SciPyHook(importlib.abc.MetaPathFinder):
    """Wrap scipy.linalg's inverses the moment SciPy's linalg is imported."""

    def __init__(self, sub_root: str) -> None:
        self.sub_root = sub_root

    def find_spec(self, name: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if name not in ("scipy.linalg", "scipy.linalg._basic"):
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return spec
        original = spec.loader.exec_module
        sub_root = self.sub_root

        def exec_module(module: ModuleType) -> None:
            original(module)
            _patch(name, sub_root)
            if name == "scipy.linalg":
                _patch("scipy.linalg._basic", sub_root)

        spec.loader.exec_module = exec_module          # type: ignore[method-assign]
        return spec


def install(sub_root: str) -> None:
    """Spy on every inverse called from files under ``sub_root`` (the submission)."""
    _patch("numpy.linalg", sub_root)
    _patch("numpy.linalg._linalg", sub_root)
    for modname in ("scipy.linalg", "scipy.linalg._basic"):   # already imported: wrap now
        _patch(modname, sub_root)
    sys.meta_path.insert(0, _SciPyHook(sub_root))
