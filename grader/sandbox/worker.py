"""The worker: import a student's package inside the sandbox and answer calls as data.

Started inside the sandbox (see ``grader.launch``) with the channel on stdin
(requests) and stdout (replies) and its :class:`~.protocol.WorkerConfig` as
JSON on the command line.  Everything here runs *before* the student's code
is imported, so the limits and the spy are in place when that code first
runs.  Then :class:`Server` answers one :class:`~.protocol.Call` at a time,
each with a :class:`~.protocol.Reply` or an :class:`~.protocol.ErrorReply`.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from . import channel, spy
from .confine import confine
from .protocol import (
    Call,
    Callback,
    CallbackError,
    CallbackReply,
    ErrorReply,
    Hello,
    ImportFailed,
    Message,
    Reply,
    ReplyError,
    WorkerConfig,
    decode,
    exception_class,
    exception_name,
)

__all__ = ["prepare", "import_package", "Server", "serve", "main"]

RECURSION_LIMIT = 3000


def prepare(cfg: WorkerConfig) -> None:
    """Trusted start-up shared by both modes: NumPy, the spy, the pre-imports."""
    sys.setrecursionlimit(RECURSION_LIMIT)
    import numpy  # noqa: F401  (every lab needs it; import it before the student does)
    spy.install(cfg.sub_root, Server.call.__code__)
    for mod in cfg.preimport:
        try:
            importlib.import_module(mod)
        except ImportError:
            pass


def flush_output() -> None:
    """Push what the student's code printed into the capture now, so it lands in the
    phase that printed it (stdout into a file is block-buffered, and a worker that is
    killed never flushes).  The student may have replaced the streams: never raise."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:
            pass


def import_package(lab: str, sub_root: str) -> tuple[ModuleType | None, Message]:
    """Import the student's package: ``(module, Hello)`` or ``(None, ImportFailed)``."""
    sys.path.insert(0, sub_root)
    spy.forbid_forks()                     # here: after the zygote's own forks
    t0 = time.perf_counter()
    try:
        module = importlib.import_module(lab)
    except BaseException as exc:           # SystemExit and KeyboardInterrupt too
        return None, ImportFailed(exception_name(exc), str(exc)[:500])
    finally:
        flush_output()                     # what the import printed belongs to the import
    public = {n: getattr(module, n, None) for n in dir(module) if not n.startswith("_")}
    return module, Hello(
        functions=tuple(n for n, v in public.items() if callable(v)),
        constants={n: v for n, v in public.items() if isinstance(v, (bool, int, float, str))},
        inv_calls=spy.count(), import_seconds=time.perf_counter() - t0)


Undo = list[tuple[dict[Any, Any], Any, Any]]


def by_name(value: Any) -> Any:
    """A kernel record (the lab's given ``Kernel``: a ``name`` and its functions) as its
    name, which every lab function taking a kernel accepts; anything else unchanged.

    A record of functions cannot cross the data-only channel, and a gated call asks
    the reference, whose own kernel of that name is the one that answers.
    """
    name = getattr(value, "name", None)
    if (isinstance(name, str) and callable(getattr(value, "weight", None))
            and callable(getattr(value, "rho", None))):
        return name
    return value


class Server:
    """Answers the trusted side's calls on one student package."""

    def __init__(self, lab: str, module: ModuleType, req: int, rep: int) -> None:
        self.lab, self.module, self.req, self.rep = lab, module, req, rep

    # -- the channel ---------------------------------------------------------
    def send(self, msg: Message) -> None:
        try:
            data = channel.encode(msg.wire())
        except Exception as exc:            # an unencodable answer: say so, as data
            data = channel.encode(ErrorReply(
                ReplyError.UNENCODABLE, msg=f"{type(exc).__name__}: {exc}"[:300],
                inv_calls=getattr(msg, "inv_calls", 0)).wire())
        channel.write_frame(self.rep, data)

    def receive(self, *kinds: type[Message]) -> Message:
        return decode(channel.read_frame(self.req), *kinds)

    # -- the loop --------------------------------------------------------------
    def run(self) -> None:
        """Answer calls until the channel closes."""
        while True:
            try:
                msg = self.receive(Call)
            except EOFError:
                return
            except channel.ProtocolError as exc:
                self.send(ErrorReply(ReplyError.BAD_REQUEST, msg=str(exc)))
                continue
            assert isinstance(msg, Call)
            self.send(self.call(msg))

    def call(self, msg: Call) -> Reply | ErrorReply:
        """Run the student's function, its gated dependencies answered by the reference."""
        called = msg.fn                 # read by the spy from this frame (see spy._from_student)
        fn = getattr(self.module, called, None)
        if not callable(fn):
            return ErrorReply(ReplyError.MISSING, msg=called)
        before = spy.count()
        with self.gated(msg.patch):
            args = [self.resolve(a) for a in msg.args]
            kwargs = {k: self.resolve(v) for k, v in msg.kwargs.items()}
            try:
                result = fn(*args, **kwargs)
            except BaseException as exc:
                reply: Reply | ErrorReply = ErrorReply(
                    ReplyError.RAISED, exception_name(exc), str(exc)[:300],
                    spy.count() - before)
            else:
                # encoded here, before the count is read (issue 27, item 7): converting
                # the answer runs the student's __float__/__iter__/properties, and what
                # they compute counts
                try:
                    reply = Reply(channel.plain(result), spy.count() - before)
                except Exception as exc:        # an unencodable answer: say so, as data
                    reply = ErrorReply(ReplyError.UNENCODABLE,
                                       msg=f"{type(exc).__name__}: {exc}"[:300],
                                       inv_calls=spy.count() - before)
        flush_output()
        return reply

    # -- dependency gating -------------------------------------------------------
    def callback(self, name: str) -> Callable[..., Any]:
        """A stand-in for ``name`` that asks the trusted side for the reference's value."""
        def ref_function(*args: Any, **kwargs: Any) -> Any:
            msg = Callback(name, [by_name(a) for a in args],
                           {k: by_name(v) for k, v in kwargs.items()})
            try:
                data = channel.encode(msg.wire())
            except Exception as exc:
                # refused here, before anything is sent: an ErrorReply in the callback's
                # place would be read as the answer to the call under way
                raise TypeError(f"{name}() got an argument the grader cannot pass on to "
                                f"the reference: {exc}") from None
            channel.write_frame(self.rep, data)
            answer = self.receive(CallbackReply, CallbackError)
            if isinstance(answer, CallbackReply):
                return answer.value
            assert isinstance(answer, CallbackError)
            cls = exception_class(answer.exc)
            if cls is None or not issubclass(cls, Exception):
                cls = ValueError
            raise cls(answer.msg)
        ref_function.__name__ = name
        return ref_function

    def own_modules(self) -> list[ModuleType]:
        """The student's package and its submodules."""
        return [m for k, m in list(sys.modules.items())
                if m is not None and (k == self.lab or k.startswith(self.lab + "."))]

    def find_own(self, name: str) -> Any:
        for m in self.own_modules():
            if name in vars(m):
                return vars(m)[name]
        return None

    def patch(self, name: str, stub: Callable[..., Any]) -> Undo:
        """Rebind every reference the student's modules hold to their ``name``.

        Module globals (so ``from .kernels import huber_weight`` elsewhere is
        patched too) and entries of module-level dicts of functions or of
        tuples of them (a kernel table).  Returns what undoes it.
        """
        original = self.find_own(name)
        undo: Undo = []

        def swap(container: dict[Any, Any], key: Any, new: Any) -> None:
            undo.append((container, key, container[key]))
            container[key] = new

        if original is None:
            vars(self.module)[name] = None
            swap(vars(self.module), name, stub)
            return undo
        for m in self.own_modules():
            g = vars(m)
            for attr, val in list(g.items()):
                if val is original:
                    swap(g, attr, stub)
                elif isinstance(val, dict):
                    for k, t in list(val.items()):
                        if t is original:
                            swap(val, k, stub)
                        elif isinstance(t, tuple) and any(e is original for e in t):
                            swap(val, k, tuple(stub if e is original else e for e in t))
        return undo

    @contextmanager
    def gated(self, names: tuple[str, ...]) -> Iterator[None]:
        """The student's ``names`` replaced by reference callbacks for the duration."""
        undo: Undo = []
        try:
            for name in names:
                undo += self.patch(name, self.callback(name))
            yield
        finally:
            for container, key, old in reversed(undo):
                container[key] = old

    def resolve(self, value: Any) -> Any:
        """Function references by name: ``{"__ref__": f}`` is the reference's ``f`` (by
        callback), ``{"__student__": f}`` the student's own."""
        if isinstance(value, dict) and len(value) == 1:
            if "__ref__" in value:
                return self.callback(value["__ref__"])
            if "__student__" in value:
                return getattr(self.module, value["__student__"])
        if isinstance(value, list):
            return [self.resolve(x) for x in value]
        if isinstance(value, tuple):
            return tuple(self.resolve(x) for x in value)
        return value


def serve(lab: str, cfg: WorkerConfig, req: int, rep: int) -> None:
    """Import the student's package, greet, and answer calls until the channel closes."""
    module, hello = import_package(lab, cfg.sub_root)
    server = Server(lab, module if module is not None else ModuleType(lab), req, rep)
    server.send(hello)
    if module is not None:
        server.run()


def main(argv: list[str] | None = None) -> None:
    """One sandbox per submission: bubblewrap started this interpreter for it."""
    lab, cfg_json = (argv or sys.argv)[1:3]
    cfg = WorkerConfig.from_json(cfg_json)
    confine(cfg)
    prepare(cfg)
    # The channel arrives on stdin/stdout.  Keep private copies and give the
    # student's code an empty stdin and a stdout that lands in the capture
    # file (fd 2), so a print() can never be mistaken for a reply.
    req, rep = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    os.dup2(2, 1)
    serve(lab, cfg, req, rep)
