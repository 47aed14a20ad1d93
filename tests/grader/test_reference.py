"""grader.reference.memoized: the same answers, computed once, handed out as copies."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from grader.reference import memoized

PKG = "toy_ref_for_memo_tests"


@pytest.fixture
def toy():
    """A toy reference package: `slow` is called directly and through `twice` in a
    submodule that imported it by name."""
    pkg, sub = types.ModuleType(PKG), types.ModuleType(f"{PKG}.inner")
    calls = []

    def slow(x, scale=1.0):
        calls.append(x.copy() if isinstance(x, np.ndarray) else x)
        return {"value": np.asarray(x, float) * scale}

    sub.slow = slow
    exec("def twice(x):\n    return slow(x)['value'] + slow(x)['value']\n", vars(sub))
    pkg.slow, pkg.twice = slow, sub.twice
    sys.modules[PKG], sys.modules[f"{PKG}.inner"] = pkg, sub
    yield pkg, sub, slow, calls
    del sys.modules[PKG], sys.modules[f"{PKG}.inner"]


def test_each_question_is_answered_once(toy):
    pkg, sub, slow, calls = toy
    x = np.arange(3.0)
    with memoized(pkg, ("slow",)):
        a = pkg.slow(x)
        b = pkg.twice(x)                       # the submodule's reference is memoized too
        c = pkg.slow(x, scale=2.0)             # a different question
        d = pkg.slow(x.astype(np.float32))     # a different dtype is a different question
    assert len(calls) == 3
    np.testing.assert_array_equal(a["value"], x)
    np.testing.assert_array_equal(b, 2 * x)
    np.testing.assert_array_equal(c["value"], 2 * x)
    assert d["value"].dtype == np.float64


def test_answers_are_copies_and_everything_is_restored(toy):
    pkg, sub, slow, calls = toy
    with memoized(pkg, ("slow",)):
        first = pkg.slow(np.ones(2))
        first["value"][:] = -7.0               # a caller spoils its copy...
        again = pkg.slow(np.ones(2))
    np.testing.assert_array_equal(again["value"], np.ones(2))   # ...not the next answer
    assert pkg.slow is slow and sub.slow is slow
    pkg.slow(np.ones(2))
    assert len(calls) == 2                     # outside a run: the function itself


def test_an_unknown_name_is_refused(toy):
    pkg, *_ = toy
    with pytest.raises(ValueError, match="no function"):
        with memoized(pkg, ("missing",)):
            pass


def test_the_package_is_memoized_while_a_proxy_stands_in_for_it(toy):
    """During a run sys.modules[<lab>] is the public checks' proxy: the real package (which
    callbacks read) is memoized all the same."""
    pkg, sub, slow, calls = toy
    sys.modules[PKG] = types.ModuleType(PKG)          # what grader.labproxy.serving does
    with memoized(pkg, ("slow",)):
        assert pkg.slow is not slow and sub.slow is not slow
        pkg.slow(np.zeros(1))
        sub.slow(np.zeros(1))
    assert len(calls) == 1


# --------------------------------------------------------------------------
# on disk: a fresh process reads the answers instead of computing them
# --------------------------------------------------------------------------

DISK_PKG = "toy_ref_on_disk"
SOURCE = '''
from dataclasses import dataclass

import numpy as np

CALLS = []


@dataclass(frozen=True)
class Gap:
    gap: float
    theta: np.ndarray
    note: tuple


def slow(c, theta):
    CALLS.append(c)
    return Gap(gap=c * 2.0, theta=np.asarray(theta, float) * c, note=("ok", c))
'''


@pytest.fixture
def on_disk(tmp_path, monkeypatch):
    """An importable toy reference package and an empty cache folder; ``fresh()`` forgets
    everything in memory, as a new process would."""
    from grader import reference

    root = tmp_path / "pkgs"
    (root / DISK_PKG).mkdir(parents=True)
    (root / DISK_PKG / "__init__.py").write_text(SOURCE)
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.setenv("GRADER_CACHE", str(tmp_path / "cache"))

    def fresh():
        reference._MEMOS.clear()
        sys.modules.pop(DISK_PKG, None)
        import importlib
        return importlib.import_module(DISK_PKG)

    yield fresh, tmp_path / "cache", root / DISK_PKG / "__init__.py"
    reference._MEMOS.clear()
    sys.modules.pop(DISK_PKG, None)


def test_a_fresh_process_reads_the_answers(on_disk):
    fresh, cache, _ = on_disk
    ref = fresh()
    with memoized(ref, ("slow",)):
        first = ref.slow(0.5, np.ones(2))
    assert ref.CALLS == [0.5] and len(list(cache.glob("*.bin"))) == 1
    ref = fresh()                                  # a new process: nothing in memory
    with memoized(ref, ("slow",)):
        again = ref.slow(0.5, np.ones(2))
        other = ref.slow(0.25, np.ones(2))
    assert ref.CALLS == [0.25]                     # 0.5 came from the file
    assert type(again) is ref.Gap and again.note == ("ok", 0.5)
    assert again.gap == first.gap and np.array_equal(again.theta, first.theta)
    assert other.gap == 0.5


def test_a_changed_reference_never_reads_old_answers(on_disk):
    fresh, cache, init = on_disk
    ref = fresh()
    with memoized(ref, ("slow",)):
        ref.slow(0.5, np.ones(2))
    init.write_text(SOURCE.replace("c * 2.0", "c * 3.0"))
    ref = fresh()
    with memoized(ref, ("slow",)):
        assert ref.slow(0.5, np.ones(2)).gap == 1.5
    assert ref.CALLS == [0.5] and len(list(cache.glob("*.bin"))) == 2


def test_a_broken_file_is_computed_again_and_off_keeps_nothing(on_disk, monkeypatch):
    fresh, cache, _ = on_disk
    ref = fresh()
    with memoized(ref, ("slow",)):
        ref.slow(0.5, np.ones(2))
    (path,) = cache.glob("*.bin")
    path.write_bytes(b"GRD1 not a frame")
    ref = fresh()
    with memoized(ref, ("slow",)):
        assert ref.slow(0.5, np.ones(2)).gap == 1.0
    assert ref.CALLS == [0.5]
    monkeypatch.setenv("GRADER_CACHE", "off")
    for p in cache.glob("*.bin"):
        p.unlink()
    ref = fresh()
    with memoized(ref, ("slow",)):
        ref.slow(0.5, np.ones(2))
    assert not list(cache.glob("*.bin"))


def test_only_the_references_own_records_come_back():
    """A file naming a dataclass outside the reference package is refused, not imported."""
    from grader.reference import _freeze, _thaw
    from grader.sandbox.channel import ProtocolError

    foreign = {"__dataclass__": "grader.limits:Limits", "fields": {}}
    with pytest.raises(ProtocolError):
        _thaw(foreign, types.ModuleType("irls_lab"))
    assert _thaw(_freeze({"a": (1, [2.0])}), types.ModuleType("x")) == {"a": (1, [2.0])}
