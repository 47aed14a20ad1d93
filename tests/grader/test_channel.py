"""Unit tests: the data-only channel (what crosses, what is refused) and the sandbox's view."""

from __future__ import annotations

import io
import json
import pickle
import struct

import numpy as np
import pytest

from grader.sandbox import channel
from grader.sandbox.channel import FnRef, ProtocolError


def _roundtrip(value):
    frame = channel.encode(value)
    magic, plen, blen = channel.HEADER.unpack(frame[:channel.HEADER.size])
    body = frame[channel.HEADER.size:]
    return channel.decode(body[:plen], body[plen:plen + blen])


def test_plain_values_cross_unchanged():
    v = {"a": (1, 2.5, None, True, "x"), "b": [np.arange(6).reshape(2, 3) * 1.5],
         "c": np.float64(3.25), "d": float("nan"), "e": np.array([True, False])}
    out = _roundtrip(v)
    assert out["a"] == (1, 2.5, None, True, "x")
    assert out["b"][0].shape == (2, 3) and out["b"][0].dtype == np.float64
    assert np.array_equal(out["b"][0], v["b"][0])
    assert out["c"] == 3.25 and isinstance(out["c"], np.float64)
    assert np.isnan(out["d"])
    assert out["e"].dtype == bool


def test_subclasses_become_plain_types():
    class Sneaky(float):
        def __eq__(self, other):
            return True

    class Arr(np.ndarray):
        def __eq__(self, other):
            return True

    out = _roundtrip((Sneaky(1.0), np.zeros(3).view(Arr)))
    assert type(out[0]) is float and out[0] != 2.0
    assert type(out[1]) is np.ndarray


@pytest.mark.parametrize("bad", [object(), np.array([object()], dtype=object),
                                 np.array([1 + 2j]), {1: 2}, b"bytes"])
def test_unsupported_values_are_refused(bad):
    with pytest.raises(ProtocolError):
        channel.encode(bad)


def test_pickled_array_in_a_forged_frame_is_refused():
    class Boom:
        def __reduce__(self):
            return (print, ("ran!",))
    buf = io.BytesIO()
    np.save(buf, np.array([Boom()], dtype=object), allow_pickle=True)
    blob = buf.getvalue()
    head = json.dumps({"i": [[0, len(blob)]]}).encode()
    body = json.dumps({"__nd__": 0}).encode()
    with pytest.raises(ProtocolError):
        channel.decode(struct.pack(">I", len(head)) + head + body, blob)
    raw = pickle.dumps(Boom())
    with pytest.raises(ProtocolError):
        channel.decode(raw, b"")


def test_caps_and_nesting():
    with pytest.raises(ProtocolError):
        channel.encode(np.zeros(channel.MAX_BLOBS // 8 + 1))
    deep = 1.0
    for _ in range(channel.MAX_DEPTH + 2):
        deep = [deep]
    with pytest.raises(ProtocolError):
        channel.encode(deep)
    with pytest.raises(ProtocolError):
        channel.encode(list(range(channel.MAX_ITEMS + 1)))


def test_every_allowed_dtype_and_layout_round_trips():
    """Each plain numeric dtype, 0-d, empty, non-contiguous and big-endian arrays come back
    equal, C-ordered, writable and little-endian; NumPy scalars keep their type (a NumPy
    bool becomes a plain bool)."""
    for dt in (np.bool_, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32,
               np.uint64, np.float16, np.float32, np.float64):
        a = (np.arange(12) % 3).astype(dt).reshape(3, 4)
        out = _roundtrip({"a": a, "t": a.T, "s": a[1, 2], "z": a[:0], "d": np.asarray(a[0, 0])})
        assert out["a"].dtype == a.dtype and np.array_equal(out["a"], a)
        assert np.array_equal(out["t"], a.T) and out["t"].flags.c_contiguous
        assert type(out["s"]) is (bool if dt is np.bool_ else type(a[1, 2]))
        assert out["s"] == a[1, 2]
        assert out["z"].shape == (0, 4) and out["d"].shape == ()
        assert out["a"].flags.writeable
    big = np.arange(5, dtype=">f8")
    back = _roundtrip(big)
    assert np.array_equal(back, big) and back.dtype == np.dtype("<f8")


def _frame(tree, blob):
    """A hand-made frame body: the JSON tree and one blob."""
    head = json.dumps({"i": [[0, len(blob)]]}).encode()
    return struct.pack(">I", len(head)) + head + json.dumps(tree).encode(), blob


@pytest.mark.parametrize("tree, blob", [
    ({"__nd__": [0, "|O", [1]]}, b"\0" * 8),                 # object dtype
    ({"__nd__": [0, "<c16", [1]]}, b"\0" * 16),              # complex
    ({"__nd__": [0, "|V8", [1]]}, b"\0" * 8),                # void / structured
    ({"__nd__": [0, "[('a', '<f8')]", [1]]}, b"\0" * 8),     # a dtype spec, not a name
    ({"__nd__": [0, ">f8", [1]]}, b"\0" * 8),                # big-endian is not a wire dtype
    ({"__nd__": [0, "<f8", [2]]}, b"\0" * 8),                # shape says 16 bytes
    ({"__nd__": [0, "<f8", [-1]]}, b"\0" * 8),               # negative dimension
    ({"__nd__": [0, "<f8", [2 ** 40, 2 ** 40]]}, b"\0" * 8), # an enormous shape
    ({"__nd__": [0, "<f8", [1.0]]}, b"\0" * 8),              # a float dimension
    ({"__nd__": [3, "<f8", [1]]}, b"\0" * 8),                # no such blob
    ({"__nd__": 0}, b"\0" * 8),                              # the old .npy reference
    ({"__npscalar__": [0, "<f8"]}, b"\0" * 4),               # a short scalar
])
def test_forged_arrays_are_refused(tree, blob):
    with pytest.raises(ProtocolError):
        channel.decode(*_frame(tree, blob))


def test_function_references_are_names_only():
    assert _roundtrip(FnRef("ref", "huber_weight")) == {"__ref__": "huber_weight"}
    with pytest.raises(ValueError):
        FnRef("ref", "os.system")


# --------------------------------------------------------------------------
# the sandbox's view of the machine
# --------------------------------------------------------------------------

def test_runtime_view_binds_no_package_directory_whole():
    """Only numpy/scipy are bound from site-packages, so an installed (editable or
    not) grader, its suites or the solutions are never inside a bound folder;
    every Python package folder under /usr is masked."""
    import importlib.util
    import site
    import sys
    from pathlib import Path

    from grader.launch import REFERENCE_PACKAGES, runtime_view

    view = runtime_view()
    binds, masks = view.binds, view.masks
    secret = [Path(importlib.util.find_spec("grader").submodule_search_locations[0]).resolve()]
    for name in REFERENCE_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None:
            secret.append(Path(spec.origin).resolve().parent)
    sites = [Path(p).resolve() for p in site.getsitepackages()] + [Path(sys.prefix).resolve()]
    for src, dst in binds:
        for s in secret:
            inside = s == src or src in s.parents
            at = dst / s.relative_to(src) if inside else None    # where it would show
            assert not inside or any(m == at or m in at.parents for m in masks), \
                f"{s} is visible through the bind of {src} at {at}"
        for sp in sites:
            covered = sp == src or src in sp.parents
            at = dst / sp.relative_to(src) if covered else None
            assert not covered or any(m == at or m in at.parents for m in masks), \
                f"site directory {sp} is visible through {src} at {at}"
        if str(dst).startswith("/rt/"):
            assert src.name in ("numpy", "numpy.libs", "scipy", "scipy.libs")


def test_a_bubblewrap_that_lends_no_capability_still_sandboxes(monkeypatch):
    """An ordinary user's probe asks bubblewrap for CAP_SYS_ADMIN of its user namespace; a
    bubblewrap that refuses (setuid builds do) is probed again without it, and workers
    then go without the file cap on /tmp instead of failing to start."""
    import shutil

    from grader import launch
    if shutil.which("bwrap") is None:
        pytest.skip("no bubblewrap")
    monkeypatch.setattr(launch.os, "geteuid", lambda: 1000)
    real = launch.Probe._argv

    def refusing(self):                 # the capability request fails, as setuid bwrap's does
        argv = real(self)
        return argv[:1] + ["--no-such-option"] + argv[1:] if self.caps else argv
    monkeypatch.setattr(launch.Probe, "_argv", refusing)
    monkeypatch.setattr(launch, "_probe", [])
    assert launch.sandbox_available() is None
    assert launch.tmp_capped() is False and launch.probe().caps is False
    monkeypatch.setattr(launch.Probe, "_argv", real)
    monkeypatch.setattr(launch, "_probe", [])
    if launch.sandbox_available() is None and launch.probe().caps:
        assert launch.tmp_capped() is True
