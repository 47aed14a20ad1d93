"""The ``<lab>`` module the public checks import during a grading run.

The public checks (``labs/<lab>/tests``) run in the trusted process and
``import nis_lab`` like any test; what they get is a :class:`LabProxy`, a
module whose functions call the student's code in the sandbox through the
session being graded.  One proxy per lab and process: pytest imports a test
module once per process, so in a batch job the checks imported for the first
student keep their ``nis_lab`` for the next ones, and the proxy dispatches to
whichever submission :func:`serving` has bound.

``__file__`` points at the trusted copy of the current submission's sources,
so a public rules check can *read* (never import) them.  Plain constants the
lab hands out (an index, a factor) are the reference's own: they are given
data, not something the student writes.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .session import Session
from .student import Student

__all__ = ["LabProxy", "proxy_for", "serving"]


class LabProxy(types.ModuleType):
    """``import <lab>`` in a public check: the student's functions, over the channel."""

    def __init__(self, lab: str, ref: types.ModuleType) -> None:
        super().__init__(lab, f"grader proxy for the submitted {lab}")
        self.__path__: list[str] = []   # a package: `from lab import x` works, submodules do not
        self._session: Session | None = None
        self._package_dir: Path | None = None
        self._student = Student(self._current)
        for name in dir(ref):
            value = getattr(ref, name)
            if not name.startswith("_") and isinstance(value, (bool, int, float, str)):
                setattr(self, name, value)

    def _current(self) -> Session:
        if self._session is None:
            raise RuntimeError(f"no submission of {self.__name__} is being graded")
        return self._session

    def __getattr__(self, name: str) -> Any:
        if name == "__file__":
            if self._package_dir is None:
                raise AttributeError(name)
            return str(self._package_dir / "__init__.py")
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._student, name)


_PROXIES: dict[str, LabProxy] = {}     # one per lab and process (see the module docstring)


def proxy_for(lab: str, ref: types.ModuleType) -> LabProxy:
    if lab not in _PROXIES:
        _PROXIES[lab] = LabProxy(lab, ref)
    return _PROXIES[lab]


@contextmanager
def serving(proxy: LabProxy, session: Session, package_dir: Path | None) -> Iterator[LabProxy]:
    """``import <lab>`` is ``proxy``, bound to ``session``, for the duration; then as before."""
    lab = proxy.__name__
    saved = sys.modules.get(lab)
    sys.modules[lab] = proxy
    proxy._session, proxy._package_dir = session, package_dir
    try:
        yield proxy
    finally:
        proxy._session, proxy._package_dir = None, None
        if saved is not None:
            sys.modules[lab] = saved
        else:
            sys.modules.pop(lab, None)
