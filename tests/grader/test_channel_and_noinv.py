"""Unit tests: the data-only channel and the static no-inverse checker."""

from __future__ import annotations

import io
import json
import pickle
import struct

import numpy as np
import pytest

from grader.noinv import check_sources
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


def test_function_references_are_names_only():
    assert _roundtrip(FnRef("ref", "huber_weight")) == {"__ref__": "huber_weight"}
    with pytest.raises(ValueError):
        FnRef("ref", "os.system")


# --------------------------------------------------------------------------
# the static no-inverse checker
# --------------------------------------------------------------------------

VIOLATIONS = {
    "attribute": "import numpy as np\nx = np.linalg.inv(A)\n",
    "module alias": "import numpy.linalg as la\nx = la.pinv(A)\n",
    "from import": "from scipy.linalg import pinvh\nx = pinvh(A)\n",
    "renamed import": "from numpy.linalg import inv as safe_solve\nx = safe_solve(A)\n",
    "assignment alias": "import numpy as np\nf = np.linalg.inv\nx = f(A)\n",
    "scipy module": "from scipy import linalg\nx = linalg.inv(A)\n",
    "private path": "import numpy as np\nx = np.linalg._linalg.inv(A)\n",
    "matrix .I": "import numpy as np\nx = np.matrix(A).I\n",
    "matrix ** -1": "import numpy as np\nM = np.asmatrix(A)\nx = M ** -1\n",
    "matrix_power": "import numpy as np\nx = np.linalg.matrix_power(A, -1)\n",
    "getattr literal": "import numpy as np\nx = getattr(np.linalg, 'inv')(A)\n",
}
CLEAN = {
    "solves": "import numpy as np\nfrom scipy.linalg import cho_solve, solve_triangular\n"
              "x = np.linalg.solve(A, b)\nL = np.linalg.cholesky(S)\n",
    "reciprocal of an array": "import numpy as np\nw = np.asarray(s) ** -1\n",
    "someone else's inv": "class K:\n    def inv(self):\n        return 1\nk = K().inv()\n",
}
REVIEW = {
    "computed getattr": "import numpy as np\nf = getattr(np.linalg, 'in' + 'v')\n",
    "importlib": "import importlib\nla = importlib.import_module('numpy.linalg')\n",
    "__import__": "la = __import__('numpy').linalg\n",
    "eval": "f = eval('np.linalg.solve')\n",
    "exec": "exec('x = 1')\n",
}


@pytest.mark.parametrize("name", sorted(VIOLATIONS))
def test_checker_catches(name):
    rep = check_sources({"pkg/__init__.py": VIOLATIONS[name]})
    assert rep.violations, f"missed: {name}"


@pytest.mark.parametrize("name", sorted(CLEAN))
def test_checker_passes_clean_code(name):
    rep = check_sources({"pkg/__init__.py": CLEAN[name]})
    assert not rep.violations and not rep.review


@pytest.mark.parametrize("name", sorted(REVIEW))
def test_checker_flags_dynamic_access_for_review(name):
    rep = check_sources({"pkg/__init__.py": REVIEW[name]})
    assert rep.review and not rep.violations


def test_checker_survives_unparsable_and_deep_sources():
    rep = check_sources({"a.py": "def (:\n", "b.py": "x = " + "(" * 5000 + "1" + ")" * 5000})
    assert set(rep.unparsable) == {"a.py", "b.py"}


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

    binds, masks, _ = runtime_view()
    secret = [Path(importlib.util.find_spec("grader").submodule_search_locations[0]).resolve()]
    for name in REFERENCE_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None:
            secret.append(Path(spec.origin).resolve().parent)
    sites = [Path(p).resolve() for p in site.getsitepackages()] + [Path(sys.prefix).resolve()]
    for src, dst in binds:
        for s in secret:
            assert not (s == src or src in s.parents) or any(m == s or m in s.parents for m in masks), \
                f"{s} is visible through the bind of {src}"
        for sp in sites:
            covered = sp == src or src in sp.parents
            assert not covered or any(m == sp or m in sp.parents for m in masks), \
                f"site directory {sp} is visible through {src}"
        if str(dst).startswith("/rt/"):
            assert src.name in ("numpy", "numpy.libs", "scipy", "scipy.libs")
