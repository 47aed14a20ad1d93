"""The data-only wire format between the trusted grader and the sandboxed worker.

A frame is ``MAGIC | json_len (4 B) | blob_len (8 B) | json | blobs``.  The
JSON part describes the value; every array travels as its raw little-endian,
C-ordered bytes inside ``blobs``, described in the JSON by a dtype string
from a fixed list of plain numeric dtypes and a shape, and is read back with
``np.frombuffer`` once the byte count matches.  Nothing is ever unpickled or
evaluated, and every size is capped *before* it is read, so a hostile worker
can neither run code in the grader nor make it allocate without bound.

The worker speaks the same format inside the sandbox, so this module
imports only the standard library and NumPy.  Reading and writing take an
optional ``wait(fd)`` hook called before each chunk, so a deadline can be put
on either direction without touching the framing.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import struct
from collections.abc import Callable
from typing import Any

import numpy as np

MAGIC = b"GRD1"
HEADER = struct.Struct(">4sIQ")
MAX_JSON = 1 << 20            # 1 MiB of structure is far more than any answer needs
MAX_BLOBS = 64 << 20          # 64 MiB of array data per message
MAX_DEPTH = 16
MAX_ITEMS = 10_000            # list/tuple/dict entries per message
MAX_STR = 4_000
CHUNK = 1 << 20               # bytes per os.read/os.write, so a wait hook runs between chunks

Wait = Callable[[int], None]  # blocks until the fd is ready, or raises

# Only plain numeric dtypes cross: no object, string, void, datetime or complex.
ALLOWED_KINDS = {"b", "i", "u", "f"}
#: the dtype strings an array may carry on the wire (little-endian or byte-order-free)
ALLOWED_DTYPES = frozenset(np.dtype(t).newbyteorder("<").str for t in (
    np.bool_, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64,
    np.float16, np.float32, np.float64, np.longdouble))
MAX_NDIM = 32


class ProtocolError(Exception):
    """The other side sent something that is not a well-formed message."""


class Record(dict):
    """A dataclass result as it arrives: a dict of its fields, also readable as attributes.

    ``encode`` sends a dataclass instance (a lab's frozen result record) as
    the dict of its fields; ``decode`` returns that dict as a ``Record``, so
    ``got["theta"]`` and ``got.theta`` both work on either side.
    """

    __slots__ = ()

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


class FnRef:
    """A function passed *by name*: the worker resolves it on its own side.

    ``FnRef("ref", "huber_weight")`` becomes a stub that calls back to the
    trusted process for the reference value (dependency gating);
    ``FnRef("student", "huber_weight")`` is the student's own function.
    """

    def __init__(self, side: str, name: str) -> None:
        if side not in ("ref", "student") or not name.isidentifier():
            raise ValueError(f"bad function reference {side}:{name}")
        self.tag = "__ref__" if side == "ref" else "__student__"
        self.name = name


# --------------------------------------------------------------------------
# encoding (both sides)
# --------------------------------------------------------------------------

def _wire_array(a: np.ndarray) -> tuple[str, bytes]:
    """(dtype string, raw little-endian C-order bytes) of a plain numeric array."""
    if a.dtype.kind not in ALLOWED_KINDS or a.dtype.fields is not None:
        raise ProtocolError(f"unsupported array dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<"))
    return a.dtype.str, a.tobytes()


def encode(obj: Any) -> bytes:
    """Serialise a plain value (None/bool/int/float/str/list/tuple/dict/ndarray)."""
    blobs: list[bytes] = []
    count = [0]

    def enc(v: Any, depth: int) -> Any:
        count[0] += 1
        if depth > MAX_DEPTH or count[0] > MAX_ITEMS:
            raise ProtocolError("value too deeply nested or too large")
        # exact type checks: a subclass of float/int/ndarray with a clever
        # __eq__ is converted to the plain base type, never passed through.
        if v is None or type(v) is bool:
            return v
        if isinstance(v, FnRef):
            return {v.tag: v.name}
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, np.generic):
            dtype, raw = _wire_array(np.asarray(v))
            blobs.append(raw)
            return {"__npscalar__": [len(blobs) - 1, dtype]}
        if isinstance(v, int):
            v = int(v)
            if abs(v) >= 2 ** 63:
                raise ProtocolError("integer out of range")
            return v
        if isinstance(v, float):
            v = float(v)
            if math.isfinite(v):
                return v
            return {"__float__": repr(v)}            # 'nan', 'inf', '-inf'
        if isinstance(v, str):
            return str(v)[:MAX_STR]
        if isinstance(v, np.ndarray):
            a = np.asarray(v)                        # drops any subclass
            if a.ndim > MAX_NDIM:
                raise ProtocolError("array has too many dimensions")
            dtype, raw = _wire_array(a)
            blobs.append(raw)
            return {"__nd__": [len(blobs) - 1, dtype, list(a.shape)]}
        if isinstance(v, tuple):
            return {"__tuple__": [enc(x, depth + 1) for x in v]}
        if isinstance(v, list):
            return [enc(x, depth + 1) for x in v]
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            v = Record((f.name, getattr(v, f.name)) for f in dataclasses.fields(v))
        if type(v) is Record:
            if not all(type(k) is str for k in v):
                raise ProtocolError("record fields must be str")
            return {"__record__": [[str(k)[:MAX_STR], enc(x, depth + 1)] for k, x in v.items()]}
        if isinstance(v, dict):
            items = []
            for k, x in v.items():
                if type(k) is not str:
                    raise ProtocolError("dict keys must be str")
                items.append([str(k)[:MAX_STR], enc(x, depth + 1)])
            return {"__dict__": items}
        raise ProtocolError(f"cannot send a value of type {type(v).__name__}")

    body = json.dumps(enc(obj, 0), allow_nan=False, separators=(",", ":")).encode()
    if len(body) > MAX_JSON:
        raise ProtocolError("message structure too large")
    index = []
    offset = 0
    for b in blobs:
        index.append([offset, len(b)])
        offset += len(b)
    if offset > MAX_BLOBS:
        raise ProtocolError("message arrays too large")
    head = json.dumps({"i": index}).encode()
    payload = struct.pack(">I", len(head)) + head + body
    return HEADER.pack(MAGIC, len(payload), offset) + payload + b"".join(blobs)


# --------------------------------------------------------------------------
# decoding (the trusted side treats every byte as hostile)
# --------------------------------------------------------------------------

def _load_blob(raw: bytes, dtype: object, shape: object) -> np.ndarray:
    """A fresh, writable array from wire bytes, once dtype and byte count check out."""
    if type(dtype) is not str or dtype not in ALLOWED_DTYPES:
        raise ProtocolError("array dtype not allowed")
    if (type(shape) is not list or len(shape) > MAX_NDIM
            or not all(type(n) is int and n >= 0 for n in shape)):
        raise ProtocolError("malformed array shape")
    dt = np.dtype(dtype)
    if math.prod(shape) * dt.itemsize != len(raw):
        raise ProtocolError("array bytes do not match its shape")
    return np.frombuffer(raw, dtype=dt).reshape(shape).copy()


def decode(payload: bytes, blob_data: bytes) -> Any:
    try:
        (hlen,) = struct.unpack(">I", payload[:4])
        if hlen > MAX_JSON:
            raise ProtocolError("index too large")
        index = json.loads(payload[4:4 + hlen])["i"]
        tree = json.loads(payload[4 + hlen:])
    except ProtocolError:
        raise
    except Exception:
        raise ProtocolError("malformed message") from None
    if not isinstance(index, list) or len(index) > MAX_ITEMS:
        raise ProtocolError("malformed blob index")
    blobs = []
    for entry in index:
        if (not isinstance(entry, list) or len(entry) != 2
                or not all(type(x) is int and x >= 0 for x in entry)
                or entry[0] + entry[1] > len(blob_data)):
            raise ProtocolError("malformed blob index")
        blobs.append(entry)
    count = [0]

    def _blob(i: object) -> bytes:
        if type(i) is not int or not 0 <= i < len(blobs):
            raise ProtocolError("malformed blob reference")
        off, n = blobs[i]
        return blob_data[off:off + n]

    def dec(v: Any, depth: int) -> Any:
        count[0] += 1
        if depth > MAX_DEPTH or count[0] > MAX_ITEMS:
            raise ProtocolError("value too deeply nested or too large")
        if v is None or type(v) in (bool, int, str):
            return v
        if type(v) is float:
            return v
        if type(v) is list:
            return [dec(x, depth + 1) for x in v]
        if type(v) is dict and len(v) == 1:
            (tag, x), = v.items()
            if tag == "__tuple__" and type(x) is list:
                return tuple(dec(y, depth + 1) for y in x)
            if tag in ("__dict__", "__record__") and type(x) is list:
                out = {} if tag == "__dict__" else Record()
                for pair in x:
                    if type(pair) is not list or len(pair) != 2 or type(pair[0]) is not str:
                        raise ProtocolError("malformed dict")
                    out[pair[0]] = dec(pair[1], depth + 1)
                return out
            if tag == "__float__" and x in ("nan", "inf", "-inf"):
                return float(x)
            if tag == "__nd__" and type(x) is list and len(x) == 3:
                return _load_blob(_blob(x[0]), x[1], x[2])
            if tag == "__npscalar__" and type(x) is list and len(x) == 2:
                return _load_blob(_blob(x[0]), x[1], [])[()]
            if tag in ("__ref__", "__student__") and type(x) is str and x.isidentifier():
                return {tag: x}
        raise ProtocolError("unknown value tag")

    return dec(tree, 0)


# --------------------------------------------------------------------------
# framing over file descriptors
# --------------------------------------------------------------------------

def write_frame(fd: int, data: bytes, wait: Wait | None = None) -> None:
    """Write one encoded frame; ``wait(fd)`` blocks until writable or raises.

    With a ``wait`` hook the descriptor should be non-blocking: a write then
    takes what the pipe has room for and the hook decides how long to wait for
    the rest, so a reader that stops reading cannot hold the writer past its
    deadline (a blocking write of a chunk larger than the pipe's free space
    would wait for the reader with no deadline at all).
    """
    view = memoryview(data)
    while view:
        if wait is not None:
            wait(fd)
        try:
            n = os.write(fd, view[:CHUNK])
        except BlockingIOError:
            continue                       # no room after all: wait again
        view = view[n:]


def read_exact(fd: int, n: int, wait: Wait | None = None) -> bytes:
    """Read exactly n bytes; ``wait(fd)`` blocks until readable or raises."""
    chunks = []
    while n:
        if wait is not None:
            wait(fd)
        chunk = os.read(fd, min(n, CHUNK))
        if not chunk:
            raise EOFError("channel closed")
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def read_frame(fd: int, wait: Wait | None = None) -> Any:
    """Read and decode one frame (sizes checked before anything is read)."""
    head = read_exact(fd, HEADER.size, wait)
    magic, plen, blen = HEADER.unpack(head)
    if magic != MAGIC:
        raise ProtocolError("bad frame magic")
    if plen > MAX_JSON * 2 + 8 or blen > MAX_BLOBS:
        raise ProtocolError("frame exceeds the size cap")
    payload = read_exact(fd, plen, wait)
    blobs = read_exact(fd, blen, wait) if blen else b""
    return decode(payload, blobs)


def plain(obj: Any) -> Any:
    """``obj`` as the other side will read it: encoded and decoded again, so any code of
    the value's own (a float subclass's ``__float__``, a list's ``__iter__``) has run by
    the time this returns, and what it returns is plain data (raises ProtocolError)."""
    data = encode(obj)
    _, plen, _ = HEADER.unpack_from(data)
    return decode(data[HEADER.size:HEADER.size + plen], data[HEADER.size + plen:])
