"""The typed protocol (messages, reply errors, exception names) and the worker's handlers.

The handlers are driven in this process through real pipes: a ``Server``
answers a toy package's calls in a thread while the test plays the trusted
side, message by message.  No sandbox is needed (none of this is the
isolation; see test_redteam.py for that).
"""

from __future__ import annotations

import os
import sys
import threading
import types

import numpy as np
import pytest

from grader.failures import RAISED, StudentRaised, raised
from grader.sandbox import channel
from grader.sandbox.channel import ProtocolError
from grader.sandbox.protocol import (
    EXCEPTION_NAMES,
    NEVER_REAL,
    Call,
    Callback,
    CallbackError,
    CallbackReply,
    ErrorReply,
    Files,
    Hello,
    ImportFailed,
    Reply,
    ReplyError,
    WorkerConfig,
    decode,
    exception_class,
    exception_name,
)
from grader.sandbox.worker import Server


def _through(msg):
    """``msg`` as the other side receives it: wire dict -> bytes -> dict -> message."""
    frame = channel.encode(msg.wire())
    _, plen, blen = channel.HEADER.unpack(frame[:channel.HEADER.size])
    body = frame[channel.HEADER.size:]
    return decode(channel.decode(body[:plen], body[plen:plen + blen]), type(msg))


MESSAGES = [
    Call("nis", [1.0, np.eye(2)], {"alpha": 0.05}, ("whiten",)),
    Hello(("nis", "whiten"), {"INDEX": 3}, 2, 0.125),
    ImportFailed("SyntaxError", "line 3"),
    Reply((np.arange(3.0), True), 1),
    ErrorReply(ReplyError.RAISED, "ValueError", "shapes differ", 0),
    Callback("weighted_lstsq", [np.ones((3, 2)), np.ones(3), np.ones(3)], {}),
    CallbackReply(np.array([1.0, 2.0])),
    CallbackError("LinAlgError", "not positive definite"),
    Files({"nis_lab/__init__.py": np.frombuffer(b"x = 1\n", np.uint8)}),
]


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
def test_every_message_crosses_unchanged(msg):
    out = _through(msg)
    assert type(out) is type(msg)
    for name, value in vars(msg).items():
        got = getattr(out, name)
        if isinstance(value, dict):
            assert set(got) == set(value)
            for k in value:
                np.testing.assert_array_equal(got[k], value[k])
        elif isinstance(value, tuple) and value and isinstance(value[0], np.ndarray):
            np.testing.assert_array_equal(got[0], value[0])
            assert got[1:] == value[1:]
        elif isinstance(value, (np.ndarray, list)):
            assert len(got) == len(value)
            for a, b in zip(got, value, strict=True):
                np.testing.assert_array_equal(a, b)
        else:
            assert got == value, name


@pytest.mark.parametrize("bad", [
    [1, 2],                                                    # not a dict
    {"op": "teleport"},                                        # unknown kind
    {"op": "hello", "functions": [], "constants": {}, "inv_calls": 0,
     "import_seconds": 0.1},                                   # a kind not expected here
    {"op": "reply", "inv_calls": 0},                           # no value
    {"op": "reply", "value": 1, "inv_calls": -1},              # a negative count
    {"op": "reply", "value": 1, "inv_calls": True},            # a bool is not a count
    {"op": "reply", "value": 1, "inv_calls": 10 ** 12},        # an implausible count
    {"op": "error", "error": "on fire", "exc": "", "msg": "", "inv_calls": 0},
    {"op": "error", "error": "raised", "exc": 7, "msg": "", "inv_calls": 0},
    {"op": "callback", "fn": ["nis"], "args": [], "kwargs": {}},
    {"op": "callback", "fn": "nis", "args": {}, "kwargs": {}},
])
def test_malformed_messages_are_protocol_errors(bad):
    with pytest.raises(ProtocolError):
        decode(bad, Reply, ErrorReply, Callback)


def test_files_must_be_byte_arrays():
    with pytest.raises(ProtocolError):
        decode({"op": "files", "files": {"a.py": np.zeros(3)}}, Files)
    with pytest.raises(ProtocolError):
        decode({"op": "files", "files": {"a.py": "x = 1"}}, Files)


def test_exception_names_most_specific_first():
    """LinAlgError is a ValueError and RecursionError a RuntimeError: each keeps its own name;
    a subclass takes its nearest listed base; anything outside the list is BaseException."""
    class Mine(KeyError):
        pass

    assert exception_name(np.linalg.LinAlgError("x")) == "LinAlgError"
    assert exception_name(RecursionError()) == "RecursionError"
    assert exception_name(NotImplementedError()) == "NotImplementedError"
    assert exception_name(Mine()) == "KeyError"
    assert exception_name(GeneratorExit()) == "BaseException"
    assert exception_class("LinAlgError") is np.linalg.LinAlgError
    assert exception_class("os.system") is None


def test_raised_classes_are_real_only_where_allowed():
    """A student's ValueError is a ValueError here (pytest.raises works); a SystemExit,
    KeyboardInterrupt or MemoryError never is; an unknown name is a plain Exception report."""
    for name in EXCEPTION_NAMES:
        err = raised(name, "m")
        assert isinstance(err, StudentRaised) and err.exc_name == name
        real = exception_class(name)
        if real is not Exception:               # every report is an Exception of ours
            assert isinstance(err, real) == (name not in NEVER_REAL), name
    assert not isinstance(RAISED["SystemExit"]("x"), SystemExit)
    assert not isinstance(RAISED["RecursionError"]("x"), RuntimeError)
    assert raised("os.system", "x").exc_name == "Exception"


def test_worker_config_round_trips():
    cfg = WorkerConfig("/sub", ("scipy.linalg",), mem_bytes=1 << 30, uid=60123)
    assert WorkerConfig.from_json(cfg.to_json()) == cfg


# --------------------------------------------------------------------------
# the worker's handlers, in this process
# --------------------------------------------------------------------------

TOY = "toy_lab_for_protocol_tests"


def _toy_package():
    mod = types.ModuleType(TOY)
    src = """
import numpy as np

def helper(x):
    return x + 1

TABLE = {"h": helper, "pair": (helper, abs)}

def double(x):
    return 2 * x

def uses_helper(x):
    return helper(x)

def uses_table(x):
    return TABLE["h"](x) + TABLE["pair"][0](x)

def apply(f, x):
    return f(x)

def singular():
    raise np.linalg.LinAlgError("not positive definite")

def deep(n=0):
    return deep(n + 1)

def weird():
    return object()
"""
    exec(compile(src, f"/nowhere/{TOY}/__init__.py", "exec"), mod.__dict__)
    return mod


@pytest.fixture
def server():
    """A Server on the toy package, in a thread; yields (send, receive)."""
    mod = _toy_package()
    sys.modules[TOY] = mod
    req_r, req_w = os.pipe()
    rep_r, rep_w = os.pipe()
    thread = threading.Thread(target=Server(TOY, mod, req_r, rep_w).run, daemon=True)
    thread.start()

    def send(msg):
        if isinstance(msg, dict):
            channel.write_frame(req_w, channel.encode(msg))
        else:
            channel.write_frame(req_w, channel.encode(msg.wire()))

    def receive(*kinds):
        return decode(channel.read_frame(rep_r), *(kinds or (Reply, ErrorReply, Callback)))

    yield send, receive, mod
    os.close(req_w)                     # EOF: the server's loop ends
    thread.join(5)
    assert not thread.is_alive()
    for fd in (req_r, rep_r, rep_w):
        os.close(fd)
    del sys.modules[TOY]


def test_a_call_is_answered_with_its_value(server):
    send, receive, _ = server
    send(Call("double", [21]))
    assert receive() == Reply(42, 0)


def test_errors_are_typed_replies(server):
    send, receive, _ = server
    send(Call("no_such_function"))
    assert receive() == ErrorReply(ReplyError.MISSING, msg="no_such_function")
    send(Call("singular"))
    err = receive()
    assert err.error is ReplyError.RAISED and err.exc == "LinAlgError"
    send(Call("deep"))
    assert receive().exc == "RecursionError"
    send(Call("weird"))
    err = receive()
    assert err.error is ReplyError.UNENCODABLE and "object" in err.msg
    send({"op": "hello", "functions": [], "constants": {}, "inv_calls": 0,
          "import_seconds": 0.0})
    assert receive().error is ReplyError.BAD_REQUEST
    send(Call("double", [1]))                       # and the worker still serves
    assert receive().value == 2


def test_gated_call_asks_the_trusted_side_and_restores(server):
    """With `helper` gated, the student's uses_helper/uses_table reach it only by callback --
    through module globals, a dict of functions and a tuple in it -- and get the trusted
    answer; afterwards every reference is the student's own again."""
    send, receive, mod = server
    original = mod.helper
    send(Call("uses_helper", [3], patch=("helper",)))
    cb = receive()
    assert cb == Callback("helper", [3], {})
    send(CallbackReply(100))
    assert receive().value == 100
    send(Call("uses_table", [1], patch=("helper",)))
    for _ in range(2):
        assert receive().fn == "helper"
        send(CallbackReply(10))
    assert receive().value == 20
    assert mod.helper is original and mod.TABLE["h"] is original
    assert mod.TABLE["pair"][0] is original
    send(Call("uses_helper", [3]))
    assert receive().value == 4


def test_callback_errors_raise_in_the_student_code(server):
    send, receive, _ = server
    send(Call("uses_helper", [3], patch=("helper",)))
    receive(Callback)
    send(CallbackError("LinAlgError", "reference refused"))
    err = receive()
    assert err.error is ReplyError.RAISED and err.exc == "LinAlgError"


def test_function_references_resolve_on_the_worker_side(server):
    send, receive, _ = server
    send(Call("apply", [{"__ref__": "helper"}, 2]))
    assert receive() == Callback("helper", [2], {})
    send(CallbackReply(-1))
    assert receive().value == -1
    send(Call("apply", [{"__student__": "double"}, 2]))
    assert receive().value == 4
