"""The gate's own rules, on the reference's real signatures (no sandbox)."""

from __future__ import annotations

import numpy as np
import pytest

import nis_lab
from grader.gates import Gate, Refused


def _gate(Y, S):
    return Gate({"nis"}, [[Y, S], {}], max_iters=100)


def test_a_callback_on_the_tests_own_numbers_is_answered():
    rng = np.random.default_rng(3)
    Y, S = rng.standard_normal((500, 2)), np.array([[2.0, 0.1], [0.1, 1.0]])
    g = _gate(Y, S)
    g.check("nis", nis_lab.nis, [Y, S], {})                  # an input passed back whole
    g.check("nis", nis_lab.nis, [Y[::7], S], {})             # a subset of what it was given
    g.check("nis", nis_lab.nis, [-0.0 * Y[:3], S], {})       # -0.0 is 0.0, as in a set


def test_a_number_the_test_never_passed_is_refused_until_the_reference_answers_it():
    Y, S = np.arange(12.0).reshape(6, 2), np.eye(2)
    g = _gate(Y, S)
    foreign = np.array([[0.5, 3.0]])
    with pytest.raises(Refused, match="not data of this test"):
        g.check("nis", nis_lab.nis, [foreign, S], {})
    g.learn(np.array([0.5]))                                # an answer of this call
    g.check("nis", nis_lab.nis, [foreign, S], {})
    with pytest.raises(Refused, match="not data of this test"):
        g.check("nis", nis_lab.nis, [np.array([[1e300, 2.0]]), S], {})   # past the table


def test_undeclared_functions_oversized_and_non_finite_arguments_are_refused():
    Y, S = np.ones((4, 2)), np.eye(2)
    g = _gate(Y, S)
    with pytest.raises(Refused, match="not gated"):
        g.check("whiten", nis_lab.whiten, [Y, S], {})
    with pytest.raises(Refused, match="larger than any input"):
        g.check("nis", nis_lab.nis, [np.ones((100, 2)), S], {})
    with pytest.raises(Refused, match="not finite"):
        g.check("nis", nis_lab.nis, [np.array([[np.nan, 1.0]]), S], {})
