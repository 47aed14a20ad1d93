"""The messages between the trusted grader and the sandboxed worker, as types.

One exchange per student call::

    trusted                                   worker
    Call(fn, args, kwargs, patch)   ------>
                                    <------   Callback(fn, args, kwargs)    (zero or more,
    CallbackReply(value)                                                     for gated calls)
      | CallbackError(exc, msg)     ------>
                                    <------   Reply(value, inv_calls)
                                                | ErrorReply(error, exc, msg, inv_calls)

and once, before the first call, the worker's ``Hello`` (the package imported)
or ``ImportFailed``; a worker forked by the zygote first receives its
submission as one ``Files`` message.

Each message is a frozen dataclass; on the wire it is a dict of its fields
plus ``"op"`` (then encoded by :mod:`.channel`, which carries plain data only).
:func:`decode` turns a received dict back into a message and raises
:class:`~.channel.ProtocolError` for anything malformed -- the trusted side
treats every message from the worker as hostile, and a wrong type, a missing
field or an unexpected kind of message is a broken worker, never a guess.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np

from .channel import MAX_STR, ProtocolError

__all__ = ["ReplyError", "EXCEPTION_NAMES", "NEVER_REAL", "exception_name", "exception_class",
           "Message", "Call", "Hello", "ImportFailed", "Reply", "ErrorReply", "Callback",
           "CallbackReply", "CallbackError", "Files", "WorkerConfig", "decode", "MAX_COUNT"]

MAX_COUNT = 10 ** 9            # an inverse-call count above this is a lie


class ReplyError(StrEnum):
    """Why a call produced no value."""

    RAISED = "raised"                # the student's function raised (ErrorReply.exc names it)
    MISSING = "missing"              # the package has no callable of that name
    UNENCODABLE = "unencodable"      # the answer is not plain data (ErrorReply.msg says why)
    BAD_REQUEST = "bad request"      # the worker could not read the request


#: Exception classes a student's call is reported as, most specific first (an
#: exception is named after the first class it is an instance of; anything
#: else is ``"BaseException"``).  The same names serve a reference callback's
#: error in the other direction.
EXCEPTION_NAMES: tuple[str, ...] = (
    "LinAlgError", "ValueError", "TypeError", "IndexError", "KeyError",
    "ZeroDivisionError", "FloatingPointError", "OverflowError", "ArithmeticError",
    "NotImplementedError", "RecursionError", "MemoryError", "AssertionError",
    "AttributeError", "RuntimeError", "SystemExit", "KeyboardInterrupt", "Exception")

#: Names the trusted process reports but never re-raises as the real class: a
#: student "raising" one must not stop pytest, nor look like the grader's own
#: failure, nor satisfy a test that expects a specific error.
NEVER_REAL: frozenset[str] = frozenset(
    {"RecursionError", "MemoryError", "SystemExit", "KeyboardInterrupt", "Exception"})


def exception_class(name: str) -> type[BaseException] | None:
    """The class called ``name`` in :data:`EXCEPTION_NAMES` (NumPy's for LinAlgError)."""
    if name not in EXCEPTION_NAMES:
        return None
    if name == "LinAlgError":
        return np.linalg.LinAlgError
    import builtins
    return getattr(builtins, name)


def exception_name(exc: BaseException) -> str:
    """The first name in :data:`EXCEPTION_NAMES` whose class ``exc`` is an instance of."""
    for name in EXCEPTION_NAMES:
        cls = exception_class(name)
        if cls is not None and isinstance(exc, cls):
            return name
    return "BaseException"


# --------------------------------------------------------------------------
# the messages
# --------------------------------------------------------------------------

def _text(value: Any, what: str) -> str:
    if type(value) is not str:
        raise ProtocolError(f"{what}: not a string")
    return value[:MAX_STR]


def _count(value: Any, what: str) -> int:
    if type(value) is not int or not 0 <= value < MAX_COUNT:
        raise ProtocolError(f"{what}: not a count")
    return value


def _names(value: Any, what: str) -> tuple[str, ...]:
    if type(value) not in (list, tuple) or not all(type(v) is str for v in value):
        raise ProtocolError(f"{what}: not a list of names")
    return tuple(value)


def _of(value: Any, kind: type, what: str) -> Any:
    if type(value) is not kind:
        raise ProtocolError(f"{what}: not a {kind.__name__}")
    return value


@dataclass(frozen=True)
class Message:
    """Base of every message: ``op`` names its kind on the wire."""

    op: ClassVar[str] = ""

    def wire(self) -> dict[str, Any]:
        """The dict that :func:`.channel.encode` sends."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["op"] = self.op
        return out

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Message:
        """Build one from a received dict (``d["op"]`` already matched); checks every field."""
        raise NotImplementedError


@dataclass(frozen=True)
class _Invocation(Message):
    """A function called by name with plain-data arguments."""

    fn: str
    args: list[Any] = field(default_factory=list)
    kwargs: dict[str, Any] = field(default_factory=dict)

    @staticmethod
    def _invocation(d: dict[str, Any]) -> tuple[str, list[Any], dict[str, Any]]:
        return (_text(d.get("fn"), "fn"), _of(d.get("args"), list, "args"),
                _of(d.get("kwargs"), dict, "kwargs"))


@dataclass(frozen=True)
class Call(_Invocation):
    """Call the student's ``fn(*args, **kwargs)``; each name in ``patch`` is answered by
    the reference over the channel while it runs (dependency gating)."""

    op: ClassVar[str] = "call"
    patch: tuple[str, ...] = ()

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Call:
        return cls(*cls._invocation(d), _names(d.get("patch"), "patch"))


@dataclass(frozen=True)
class Hello(Message):
    """The student's package imported; what it exports."""

    op: ClassVar[str] = "hello"
    functions: tuple[str, ...] = ()
    constants: dict[str, Any] = field(default_factory=dict)
    inv_calls: int = 0
    import_seconds: float = 0.0

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Hello:
        seconds = d.get("import_seconds")
        if type(seconds) not in (int, float):
            raise ProtocolError("import_seconds: not a number")
        return cls(_names(d.get("functions"), "functions"), _of(d.get("constants"), dict,
                   "constants"), _count(d.get("inv_calls"), "inv_calls"), float(seconds))


@dataclass(frozen=True)
class _Raised(Message):
    """An exception, by name (one of :data:`EXCEPTION_NAMES`), and its message."""

    exc: str
    msg: str = ""

    @classmethod
    def parse(cls, d: dict[str, Any]) -> _Raised:
        return cls(_text(d.get("exc"), "exc"), _text(d.get("msg"), "msg"))


@dataclass(frozen=True)
class ImportFailed(_Raised):
    """Importing the student's package raised ``exc`` with ``msg``."""

    op: ClassVar[str] = "import_failed"


@dataclass(frozen=True)
class Reply(Message):
    """The call's answer, and how many inverses the student's code called meanwhile."""

    op: ClassVar[str] = "reply"
    value: Any
    inv_calls: int = 0

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Reply:
        if "value" not in d:
            raise ProtocolError("reply without a value")
        return cls(d["value"], _count(d.get("inv_calls"), "inv_calls"))


@dataclass(frozen=True)
class ErrorReply(Message):
    """The call produced no value: ``error`` says why; for RAISED, ``exc`` names the class."""

    op: ClassVar[str] = "error"
    error: ReplyError
    exc: str = ""
    msg: str = ""
    inv_calls: int = 0

    def wire(self) -> dict[str, Any]:
        return dict(super().wire(), error=self.error.value)

    @classmethod
    def parse(cls, d: dict[str, Any]) -> ErrorReply:
        try:
            error = ReplyError(d.get("error"))
        except ValueError:
            raise ProtocolError("unknown reply error") from None
        return cls(error, _text(d.get("exc"), "exc"), _text(d.get("msg"), "msg"),
                   _count(d.get("inv_calls"), "inv_calls"))


@dataclass(frozen=True)
class Callback(_Invocation):
    """The student's code called a gated function: answer with the reference's value."""

    op: ClassVar[str] = "callback"

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Callback:
        return cls(*cls._invocation(d))


@dataclass(frozen=True)
class CallbackReply(Message):
    """The reference's value for a callback."""

    op: ClassVar[str] = "callback_reply"
    value: Any

    @classmethod
    def parse(cls, d: dict[str, Any]) -> CallbackReply:
        if "value" not in d:
            raise ProtocolError("callback reply without a value")
        return cls(d["value"])


@dataclass(frozen=True)
class CallbackError(_Raised):
    """The reference raised ``exc``, or the callback was refused; the worker raises it in
    the student's code."""

    op: ClassVar[str] = "callback_error"


@dataclass(frozen=True)
class Files(Message):
    """A submission's sources for a worker forked by the zygote: path -> bytes as uint8."""

    op: ClassVar[str] = "files"
    files: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def parse(cls, d: dict[str, Any]) -> Files:
        files = _of(d.get("files"), dict, "files")
        for data in files.values():
            if type(data) is not np.ndarray or data.dtype != np.uint8 or data.ndim != 1:
                raise ProtocolError("files: not byte arrays")
        return cls(files)


_KINDS: dict[str, type[Message]] = {k.op: k for k in (
    Call, Hello, ImportFailed, Reply, ErrorReply, Callback, CallbackReply, CallbackError, Files)}


def decode(obj: Any, *expected: type[Message]) -> Message:
    """The message ``obj`` (a decoded frame) is, if it is one of the ``expected`` kinds."""
    if type(obj) is not dict:
        raise ProtocolError("a message is a dict")
    kind = _KINDS.get(obj.get("op"))
    if kind is None or kind not in expected:
        raise ProtocolError(f"unexpected message {str(obj.get('op'))[:40]!r}")
    return kind.parse(obj)


# --------------------------------------------------------------------------
# the worker's configuration (trusted side -> worker, as JSON on its command line)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class WorkerConfig:
    """Everything a worker needs to know before it imports the student's package.

    Sizes in bytes, times in seconds; ``None`` leaves a limit as it is.
    ``uid`` is the unprivileged user the worker drops to (root outside the
    sandbox only); ``tmp_bytes`` and ``tmp_inodes`` size the private ``/tmp``
    a worker (as root) or a zygote's child mounts for itself.
    """

    sub_root: str                           # the folder holding <lab>/ (put first on sys.path)
    preimport: tuple[str, ...] = ()         # trusted imports before the student's
    mem_bytes: int | None = None            # RLIMIT_AS
    cpu_seconds: int | None = None          # RLIMIT_CPU
    fsize_bytes: int | None = None          # RLIMIT_FSIZE
    nofile: int | None = None               # RLIMIT_NOFILE
    nproc: int | None = None                # RLIMIT_NPROC (meaningful once uid is dropped)
    tmp_bytes: int | None = None
    tmp_inodes: int | None = None           # files + folders in that /tmp (tmpfs nr_inodes)
    uid: int | None = None

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> WorkerConfig:
        d = json.loads(text)
        d["preimport"] = tuple(d.get("preimport", ()))
        return cls(**d)
