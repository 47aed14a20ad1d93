"""The answer checker: the significant-figure rule made precise, and the input forms.

Expected values are computed here independently (plain arithmetic, SciPy)
or are the lesson's printed figures, cited by row.
"""

from __future__ import annotations

import math

import pytest
from scipy.stats import chi2

from drills.bank import BY_ID
from drills.check import Rule, Unreadable, judge, read_answer

FLOPS_1515 = 1515.0 ** 3                       # lesson Ch. 5 §7 row 5: "1,515³ = 3.5 × 10⁹"
GATE_2D = float(chi2.ppf(0.95, 2))             # lesson prints 5.991
GATE_6 = float(chi2.ppf(0.95, 6))              # lesson prints 12.59
RANSAC = math.log(0.01) / math.log(1 - 0.5 ** 4)   # lesson prints 71.4 -> 72


DEFAULT_RULE = Rule()


def ok(text, value, unit="number", rule=DEFAULT_RULE):
    return judge(read_answer(text, unit), value, rule).correct


@pytest.mark.parametrize("text, right", [
    ("6", True), ("6.0", True), ("5.99", True), ("5.991", True), ("5.9915", True),
    ("5.9", False), ("5", False), ("7", False), ("6.1", False),
])
def test_one_significant_figure_for_5991(text, right):
    """6 is 5.991 to one figure and 6.0 to two; 5.9 is neither."""
    assert ok(text, GATE_2D) is right


@pytest.mark.parametrize("text, right", [
    ("2 kB", True), ("1.8 kB", True), ("1800", True), ("1,800", True), ("2000", True),
    ("2e3", True), ("2k", True), ("1800 B", True), ("1.7 kB", False), ("3 kB", False),
    ("1.9 kB", False),
])
def test_bytes_of_a_15_state_covariance(text, right):
    assert ok(text, 15 * 15 * 8.0, "bytes") is right


@pytest.mark.parametrize("text, right", [
    ("3e9", True), ("3.5e9", True), ("3.48×10^9", True), ("3.5 G", True), ("3x10^9", True),
    ("3×10⁹", True), ("4e9", False), ("4×10^9", False), ("3.4e9", False),
])
def test_flops_at_n_1515(text, right):
    """3.48e9 is 3e9 to one figure: the lesson's 4e9 is the double rounding it marks wrong."""
    assert ok(text, FLOPS_1515, "flop") is right


@pytest.mark.parametrize("text, right", [
    ("70", True), ("72", True), ("71.4", True), ("71", True), ("72 iterations", True),
    ("80", False), ("73", False), ("60", False),
])
def test_iteration_count_accepts_the_ceiling_or_the_ratio(text, right):
    rule = Rule(alternates=(RANSAC,))
    assert ok(text, math.ceil(RANSAC), "count", rule) is right


@pytest.mark.parametrize("text, right", [("13", True), ("12.6", True), ("12.59", True),
                                         ("10", False), ("12", False), ("1e1", False)])
def test_a_row_judged_at_two_figures(text, right):
    """One figure of 12.59 is 10, a gate that keeps only 87.5 % of honest 6-DOF data."""
    assert chi2.cdf(10, 6) == pytest.approx(0.875, abs=5e-4)
    assert ok(text, GATE_6, rule=Rule(min_sig=2)) is right


@pytest.mark.parametrize("text, right", [("0", False), ("0.003", False), ("0.0031", True),
                                         ("0.00308", True), ("3.1e-3", True)])
def test_no_answer_is_coarser_than_the_value(text, right):
    assert ok(text, 0.0030805, rule=Rule(min_sig=2)) is right


@pytest.mark.parametrize("text, unit, value", [
    ("6", "number", 6.0), ("6.0", "number", 6.0), ("2e4", "count", 2e4), ("2E4", "count", 2e4),
    ("20000", "count", 2e4), ("20,000", "count", 2e4), ("20k", "count", 2e4),
    ("3 thousand", "count", 3e3), ("2 kB", "bytes", 2e3), ("18.4 MB", "bytes", 18.4e6),
    ("1 KiB", "bytes", 1024.0), ("28.8 kB/s", "bytes/s", 28800.0), ("1.3σ", "sigma", 1.3),
    ("1.3 sigma", "sigma", 1.3), ("5 cm", "metre", 0.05), ("0.05 m", "metre", 0.05),
    ("58 us", "second", 58e-6), ("58 µs", "second", 58e-6), ("125x", "times", 125.0),
    ("125×", "times", 125.0), ("18.8%", "percent", 18.8), ("1/2", "fraction", 0.5),
    ("50%", "fraction", 0.5), ("−0.0924", "number", -0.0924), ("4x10^9", "flop", 4e9),
    ("10^9", "flop", 1e9), ("4 × 10^-3", "number", 4e-3),
])
def test_input_forms(text, unit, value):
    assert read_answer(text, unit).value == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("text, sig", [("6", 1), ("6.0", 2), ("20000", 1), ("72", 2),
                                       ("0.0997", 3), ("1,800", 2), ("2.900e-3", 4), ("20k", 1)])
def test_significant_figures_as_written(text, sig):
    assert read_answer(text, "bytes" if "k" in text else "number").sig == sig


@pytest.mark.parametrize("text, unit", [("", "number"), ("   ", "number"), ("abc", "number"),
                                        ("6 parsecs", "bytes"), ("1/0", "fraction"),
                                        ("5 kg", "metre"), ("six", "number")])
def test_unreadable_answers_raise(text, unit):
    with pytest.raises(Unreadable):
        read_answer(text, unit)


def test_the_message_says_what_the_right_rounding_is():
    v = judge(read_answer("4e9", "flop"), FLOPS_1515)
    assert not v.correct and "3×10^9" in v.message
    v = judge(read_answer("10"), GATE_6, Rule(min_sig=2))
    assert not v.correct and "at least 2" in v.message and "13" in v.message
    assert not v.message.startswith("wrong")        # 10 is 12.59 to the one figure written


@pytest.mark.parametrize("text", ["400", "20", "1", "4e2", "-13"])
def test_a_wrong_answer_is_told_it_is_wrong_before_precision(text):
    # none of these is 12.59 even to the figures it was written with (|a - 12.59| is more
    # than half a unit in its own last digit), so the first word is the verdict
    v = judge(read_answer(text), GATE_6, Rule(min_sig=2))
    assert not v.correct
    assert v.message.startswith("wrong") and "significant figures (" not in v.message
    assert "13" in v.message and text in v.message
    assert "wants" not in v.message


# -- the canonical published value ------------------------------------------------------------

def test_huber_accepts_the_published_constants_roundings():
    """The root is 1.3449975 (it rounds to 1.34); the constant is published as 1.345, which rounds
    to 1.35. Both roundings are right on the three-figure constants row, 1.346 is not."""
    from scipy.integrate import quad
    from scipy.optimize import brentq
    from scipy.stats import norm

    def eff(k):
        e2 = quad(lambda z: min(abs(z), k) ** 2 * norm.pdf(z), -40, 40, points=[-k, k])[0]
        return (norm.cdf(k) - norm.cdf(-k)) ** 2 / e2
    root = brentq(lambda k: eff(k) - 0.95, 1.0, 2.0, xtol=1e-13)
    assert round(root, 2) == 1.34 and abs(root - 1.345) < 5e-4       # why the rule is needed
    item = BY_ID["const-1345"].item()
    assert item.solution.value == pytest.approx(root, abs=1e-9)
    for text, right in (("1.35", True), ("1.34", True), ("1.345", True), ("1.3450", True),
                        ("1.346", False), ("1.36", False), ("1.3", False)):
        verdict = judge(read_answer(text, "sigma"), item.solution.value, item.rule)
        assert verdict.correct is right, text
    # without the canonical value 1.35 is wrong: the rule is what admits it
    bare = Rule(min_sig=3)
    assert not judge(read_answer("1.35", "sigma"), item.solution.value, bare).correct


def test_the_canonical_value_applies_only_at_its_own_parameters():
    """At 90 % efficiency 1.345 is no answer, and no canonical value rides along."""
    item = BY_ID["huber-delta"].item({"eff": 0.90})
    assert item.rule.canonical == ()
    assert not judge(read_answer("1.345", "sigma"), item.solution.value, item.rule).correct


def test_a_canonical_value_that_is_not_the_computation_is_refused():
    """Fail closed: a published value that differs from the computed value beyond its own digits
    is a bug (a typo, a stale constant), not a second right answer."""
    with pytest.raises(ValueError, match="canonical"):
        judge(read_answer("1.35"), 1.3449975, Rule(min_sig=3, canonical=("1.347",)))
    with pytest.raises(ValueError, match="canonical"):
        judge(read_answer("1.35"), 1.3449975, Rule(min_sig=3, canonical=("1.35",)))
