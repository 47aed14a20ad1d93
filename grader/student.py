"""``student.nis(y, S)``: the student's package as hidden tests call it.

Every attribute is a function that sends the call to the sandboxed worker
through the current :class:`~grader.session.Session` and returns the answer
as plain data (or raises a :class:`~grader.failures.StudentFailure`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    from .session import Session

__all__ = ["Student", "Clock"]


class Clock(NamedTuple):
    """Seconds now (``read()``), and whether they are the worker's CPU seconds."""

    read: Callable[[], float]
    cpu: bool


class Student:
    """``student.nis(y, S)`` -> ``session.call("nis", (y, S))``.

    ``student.gated("nis").rolling_nis(Y, S)`` runs the student's
    ``rolling_nis`` with their ``nis`` replaced by the reference, answered
    over the channel, so a bug in ``nis`` is not charged twice.
    ``student.with_timeout(s)`` gives each call ``s`` seconds instead of the
    default.
    """

    def __init__(self, session: Callable[[], Session], patch: tuple[str, ...] = (),
                 timeout: float | None = None) -> None:
        self._session = session           # a getter: a batch job grades many sessions
        self._patch = tuple(patch)
        self._timeout = timeout

    def gated(self, *names: str) -> Student:
        return Student(self._session, self._patch + names, self._timeout)

    def with_timeout(self, seconds: float) -> Student:
        return Student(self._session, self._patch, seconds)

    def clock(self) -> Clock:
        """A clock for timing this student's calls: the CPU seconds of the worker's
        processes, counted by the host's kernel (blind to the machine's other load, out of
        the submission's reach), or the wall clock where the kernel does not expose them
        (``Clock.cpu`` says which).  Compare only readings of one clock, taken in one test."""
        session = self._session
        if session().cpu_seconds() is None:
            return Clock(time.perf_counter, cpu=False)

        def cpu() -> float:
            seconds = session().cpu_seconds()
            if seconds is None:              # the worker ended: the next call raises anyway
                raise RuntimeError("the worker's CPU time is no longer readable")
            return seconds
        return Clock(cpu, cpu=True)

    def __getattr__(self, name: str) -> Callable[..., Any]:
        if name.startswith("_"):
            raise AttributeError(name)

        def call(*args: Any, **kwargs: Any) -> Any:
            return self._session().call(name, args, kwargs, patch=self._patch,
                                        timeout=self._timeout)
        call.__name__ = name
        return call
