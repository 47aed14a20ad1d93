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
