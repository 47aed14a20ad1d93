"""A deadline on trusted work in this process: the reference answering a callback.

The reference's functions are trusted code, but a callback's arguments come
from the student: without a deadline a request crafted to be slow (many
sweeps, a search that never narrows) would run in the grader for as long as
it likes.  :func:`deadline` arms ``ITIMER_REAL`` for the time left; when it
fires, :class:`Expired` is raised in the middle of whatever Python code is
running (a loop of NumPy calls stops between two of them).  ``Expired`` is a
``BaseException``, so no ``except Exception`` in the reference swallows it.

Signals reach only the main thread (where a grading run's pytest runs); in
any other thread a timer thread raises ``Expired`` asynchronously instead.
"""

from __future__ import annotations

import ctypes
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["Expired", "deadline"]


class Expired(BaseException):
    """The work under a :func:`deadline` ran past it."""


def _fire(signum: int, frame: Any) -> None:
    raise Expired("deadline passed")


@contextmanager
def _thread_deadline(seconds: float) -> Iterator[None]:
    """Off the main thread: a timer thread raises :class:`Expired` in this one
    (``PyThreadState_SetAsyncExc``, delivered at its next bytecode)."""
    target = ctypes.c_ulong(threading.get_ident())
    done = threading.Event()

    def fire() -> None:
        if not done.wait(max(float(seconds), 1e-3)):
            ctypes.pythonapi.PyThreadState_SetAsyncExc(target, ctypes.py_object(Expired))

    timer = threading.Thread(target=fire, daemon=True)
    timer.start()
    try:
        yield
    finally:
        done.set()
        timer.join()
        # a shot fired just as the body ended is withdrawn, never left pending
        ctypes.pythonapi.PyThreadState_SetAsyncExc(target, None)


@contextmanager
def deadline(seconds: float) -> Iterator[None]:
    """Raise :class:`Expired` in the body once ``seconds`` have passed (main thread only).

    Nested use keeps the earlier outer deadline: the inner timer is never set
    later than what was left of the outer one, and the outer one is re-armed
    on the way out.
    """
    if threading.current_thread() is not threading.main_thread():
        with _thread_deadline(seconds):
            yield
        return
    seconds = max(float(seconds), 1e-3)
    outer_left, _ = signal.getitimer(signal.ITIMER_REAL)
    t0 = time.monotonic()
    previous = signal.signal(signal.SIGALRM, _fire)
    if outer_left:
        seconds = min(seconds, outer_left)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer_left:
            rest = outer_left - (time.monotonic() - t0)
            signal.setitimer(signal.ITIMER_REAL, max(rest, 1e-3))
