"""The trusted side's handle on one submission: ``student.nis(y, S)`` as RPC.

A :class:`Session` owns the sandboxed worker of one submission: it starts it
(early, so the student's imports overlap our own), restarts it after a crash
(a bounded number of times, so one function that kills the process does not
zero the others), enforces the per-call deadline and the per-submission
budget, answers the worker's callbacks for reference values, and records the
stretches of student output by phase.  Every value it returns was decoded
from bytes by :mod:`grader.channel`: plain floats, ints, bools, strings,
tuples, lists and ``ndarray``s -- never an object the student made.
"""

from __future__ import annotations

import builtins
import sys
import time
from pathlib import Path

import numpy as np

from . import channel
from .channel import FnRef
from .sandbox import CallTimeout, Limits, Worker, WorkerDied, ZygoteWorker

MAX_RESTARTS = 4


class StudentFailure(Exception):
    """Base of everything a student's call can do instead of answering."""

    kind = "failed"

    def short(self) -> str:
        return self.kind


class StudentRaised(StudentFailure):
    """The student's function raised; ``exc_name`` is the nearest known class."""

    exc_name = "Exception"

    def short(self):
        return f"your code raised {self.exc_name}"


class StudentTimeout(StudentFailure):
    kind = "timed out"

    def short(self):
        return "your code did not finish in time"


class StudentCrashed(StudentFailure):
    kind = "crashed"

    def short(self):
        return "the process running your code died"


class StudentImportFailed(StudentFailure):
    kind = "import failed"

    def short(self):
        return "your package could not be imported"


class StudentMissing(StudentFailure):
    kind = "missing"

    def short(self):
        return "the function is missing from your package"


class BadAnswer(StudentFailure):
    kind = "unreadable answer"

    def short(self):
        return "your function returned something that is not plain numbers or arrays"


class BudgetExhausted(StudentFailure):
    kind = "budget exhausted"

    def short(self):
        return "the time budget for the whole submission was used up"


def _raised_classes():
    """StudentRaised subclasses that are also the real class, for pytest.raises."""
    out = {}
    bases = {"LinAlgError": np.linalg.LinAlgError}
    for name in ("LinAlgError", "ValueError", "TypeError", "IndexError", "KeyError",
                 "ZeroDivisionError", "FloatingPointError", "OverflowError",
                 "ArithmeticError", "NotImplementedError", "AssertionError",
                 "AttributeError", "RuntimeError"):
        base = bases.get(name) or getattr(builtins, name)
        out[name] = type(f"Student{name}", (StudentRaised, base), {"exc_name": name})
    # these must never become the real thing inside the trusted process
    for name in ("SystemExit", "KeyboardInterrupt", "MemoryError", "RecursionError",
                 "Exception", "BaseException"):
        out[name] = type(f"Student{name}", (StudentRaised,), {"exc_name": name})
    return out


RAISED = _raised_classes()


def _ref_names(value, acc):
    if isinstance(value, FnRef) and value.tag == "__ref__":
        acc.add(value.name)
    elif isinstance(value, (list, tuple)):
        for v in value:
            _ref_names(v, acc)
    elif isinstance(value, dict):
        for v in value.values():
            _ref_names(v, acc)
    return acc


class Session:
    """One submission's worker(s), budget and log."""

    def __init__(self, lab, sub_root: Path, capture: Path, ref=None,
                 limits: Limits | None = None, sandboxed=True, preimport=(), zygote=None):
        self.lab = lab
        self.sub_root = Path(sub_root)
        self.capture = Path(capture)
        self.capture.touch()
        self.ref = ref
        self.limits = limits or Limits()
        self.sandboxed = sandboxed
        self.preimport = tuple(preimport)
        self.zygote = zygote             # a warm sandbox to fork workers from (batch jobs)
        self.worker: Worker | None = None
        self.restarts = 0
        self.used = 0.0                 # wall seconds spent in calls (the budget)
        self.inv_calls = 0
        self.import_error: str | None = None
        self.hello: dict | None = None
        self.events: list[str] = []     # instructor log
        self.phase = "import"
        self.output_spans: list[tuple[str, int, int]] = []
        self.deadline: float | None = None   # set per test by the plugin
        self.calls = 0

    # -- lifecycle -------------------------------------------------------
    def start(self):
        if self.worker is None and self.import_error is None:
            if self.zygote is not None and self.zygote.alive():
                try:
                    self.worker = ZygoteWorker(self.lab, self.sub_root, self.capture,
                                               self.limits, zygote=self.zygote).start()
                    return self
                except WorkerDied as exc:        # a broken zygote: a fresh sandbox instead
                    self.events.append(f"zygote unusable ({exc}); one sandbox per submission")
                    self.zygote.close()
                    self.zygote = None
            self.worker = Worker(self.lab, self.sub_root, self.capture, self.limits,
                                 sandboxed=self.sandboxed, preimport=self.preimport).start()
        return self

    def _ensure(self):
        if self.import_error is not None:
            raise StudentImportFailed(self.import_error)
        if self.worker is None:
            if self.restarts >= MAX_RESTARTS:
                raise StudentCrashed("too many restarts")
            self.restarts += 1
            self.start()
        w = self.worker
        if w.hello is None:
            start_size = self._size()
            try:
                hello = w.wait_hello()
            except CallTimeout:
                self.worker = None
                self.import_error = "importing the package took too long"
                self.events.append(self.import_error)
                raise StudentImportFailed(self.import_error) from None
            except WorkerDied as exc:
                self.worker = None
                self.import_error = f"the worker {exc} while importing the package"
                self.events.append(self.import_error)
                raise StudentImportFailed(self.import_error) from None
            finally:
                self._span("import", start_size)
            if not isinstance(hello, dict) or hello.get("op") != "hello":
                w.kill()
                self.worker = None
                self.import_error = "the worker sent a malformed greeting"
                raise StudentImportFailed(self.import_error)
            if not hello.get("ok"):
                w.kill()
                self.worker = None
                exc = hello.get("exc", "Exception")
                self.import_error = f"importing the package raised {exc}"
                self.events.append(f"{self.import_error}: {str(hello.get('msg', ''))[:200]}")
                raise StudentImportFailed(self.import_error)
            self.hello = hello
            self.inv_calls += _count(hello.get("inv_calls"))
        return w

    def close(self):
        if self.worker is not None:
            self.worker.close()
            self.worker = None

    # -- output bookkeeping ------------------------------------------------
    def _size(self):
        try:
            return self.capture.stat().st_size
        except OSError:
            return 0

    def _span(self, phase, start):
        end = self._size()
        if end > start:
            self.output_spans.append((phase, start, end))

    def output(self, phases, limit):
        """Student output from the given phases, truncated to ``limit`` bytes."""
        chunks = []
        total = 0
        with open(self.capture, "rb") as f:
            for phase, a, b in self.output_spans:
                if phase not in phases or total >= limit:
                    continue
                f.seek(a)
                data = f.read(min(b - a, limit - total))
                total += len(data)
                chunks.append(data)
        text = b"".join(chunks).decode("utf-8", errors="replace")
        full = sum(b - a for p, a, b in self.output_spans if p in phases)
        if full > total:
            text += f"\n[... output truncated: {full - total} more bytes not shown]\n"
        return text

    # -- calls ---------------------------------------------------------------
    def call(self, fn, args=(), kwargs=None, patch=(), timeout=None):
        kwargs = kwargs or {}
        left = self.limits.budget_seconds - self.used
        if left <= 0:
            raise BudgetExhausted("budget used up")
        w = self._ensure()
        limit = min(timeout or self.limits.call_seconds, left)
        now = time.monotonic()
        if self.deadline is not None:
            limit = min(limit, max(self.deadline - now, 0.05))
        deadline = now + limit
        allowed = set(patch) | _ref_names(list(args), set()) | _ref_names(kwargs, set())
        allowed.discard(fn)                   # never the reference of the function under test
        start_size = self._size()
        self.calls += 1
        try:
            w.send({"op": "call", "fn": fn, "args": list(args), "kwargs": kwargs,
                    "patch": list(patch)})
            while True:
                reply = w.recv(deadline)
                if isinstance(reply, dict) and reply.get("op") == "callback":
                    self._answer_callback(w, reply, allowed)
                    continue
                break
        except CallTimeout:
            self.worker = None
            self.events.append(f"{fn}(): timed out after {limit:.1f} s; worker killed")
            raise StudentTimeout(fn) from None
        except WorkerDied as exc:
            self.worker = None
            self.events.append(f"{fn}(): the worker {exc}")
            raise StudentCrashed(str(exc)) from None
        finally:
            self.used += time.monotonic() - now
            self._span(self.phase, start_size)
        if not isinstance(reply, dict):
            raise BadAnswer("malformed reply")
        self.inv_calls += _count(reply.get("inv_calls"))
        if reply.get("ok") is True and "value" in reply:
            return reply["value"]
        err = reply.get("error")
        if err == "raised":
            name = reply.get("exc") if reply.get("exc") in RAISED else "Exception"
            raise RAISED[name](str(reply.get("msg", ""))[:300])
        if err == "missing":
            raise StudentMissing(fn)
        if err == "unencodable":
            raise BadAnswer(str(reply.get("detail", ""))[:200])
        raise BadAnswer("malformed reply")

    def _ref_function(self, name):
        """The reference's function ``name``, from the package or one of its modules."""
        if self.ref is None or not isinstance(name, str):
            return None
        fn = getattr(self.ref, name, None)
        if callable(fn):
            return fn
        prefix = self.ref.__name__ + "."
        for key, mod in sorted(sys.modules.items()):
            if key.startswith(prefix) and callable(getattr(mod, name, None)):
                return getattr(mod, name)
        return None

    def _answer_callback(self, w, msg, allowed):
        name = msg.get("fn")
        args = msg.get("args", [])
        kwargs = msg.get("kwargs", {})
        fn = self._ref_function(name) if name in allowed else None
        if fn is None or not isinstance(args, list) or not isinstance(kwargs, dict):
            w.send({"ok": False, "exc": "RuntimeError", "msg": "callback not allowed"})
            return
        try:
            value = fn(*args, **kwargs)
            data = {"ok": True, "value": value}
        except np.linalg.LinAlgError as exc:
            data = {"ok": False, "exc": "LinAlgError", "msg": str(exc)[:200]}
        except Exception as exc:
            data = {"ok": False, "exc": type(exc).__name__ if type(exc).__name__ in
                    ("ValueError", "TypeError", "ZeroDivisionError") else "ValueError",
                    "msg": str(exc)[:200]}
        try:
            w.send(data)
        except channel.ProtocolError:
            w.send({"ok": False, "exc": "ValueError", "msg": "reference value too large"})


def _count(v):
    return v if type(v) is int and 0 <= v < 10**9 else 0


class Student:
    """``student.nis(y, S)`` -> ``session.call("nis", ...)``.

    ``student.gated("nis").rolling_nis(Y, S)`` runs the student's
    ``rolling_nis`` with their ``nis`` replaced by the reference, answered
    over the channel, so a bug in ``nis`` is not charged twice.
    """

    def __init__(self, session_getter, patch=(), timeout=None):
        self._get = session_getter
        self._patch = tuple(patch)
        self._timeout = timeout

    def gated(self, *names):
        return Student(self._get, self._patch + names, self._timeout)

    def with_timeout(self, seconds):
        return Student(self._get, self._patch, seconds)

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)

        def call(*args, **kwargs):
            return self._get().call(name, args, kwargs, patch=self._patch,
                                    timeout=self._timeout)
        call.__name__ = name
        return call
