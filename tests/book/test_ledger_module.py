"""The ledger's own machinery: reading printed numbers and judging agreement."""

import json
import math

import pytest
from audit import verdict_errors

from course.book.ledger import (
    DEFAULT_BASIS,
    STATUSES,
    ClaimTest,
    Ledger,
    Status,
    Tolerance,
    compare,
    decide,
    parse_printed,
    tolerance_for,
)


@pytest.mark.parametrize("text, value, tol", [
    ("0.647", 0.647, 0.0005),
    ("400", 400.0, 0.5),
    ("1,800", 1800.0, 0.5),
    ("\u22120.100", -0.1, 0.0005),
    ("-1.2", -1.2, 0.05),
    ("3.5e9", 3.5e9, 0.05e9),
    ("2.900e-3", 2.9e-3, 0.0005e-3),
    ("1.4\u00d710^5", 1.4e5, 0.05e5),
])
def test_printed_numbers_read_with_half_a_last_digit(text, value, tol):
    """A printed number claims its value to half a unit in its last digit."""
    v, t, _ = parse_printed(text)
    assert math.isclose(v, value, rel_tol=1e-12)
    assert math.isclose(t, tol, rel_tol=1e-12)


def test_bare_power_of_ten_is_an_order_of_magnitude():
    """'10^35' is a claim about the exponent only: half a decade either way."""
    v, t, basis = parse_printed("10^35")
    assert (v, t, basis) == (1e35, 0.5, "log10")
    assert compare(7.1e34, v, t, basis)
    assert not compare(2e33, v, t, basis)


@pytest.mark.parametrize("bad", ["", "about 5", "1.2.3", "0.6-0.9"])
def test_unreadable_printed_values_are_refused(bad):
    with pytest.raises(ValueError):
        parse_printed(bad)


def test_statuses():
    """agrees / erratum / new / measured / DISAGREES are decided by comparison."""
    led = Ledger("t", glue=False)
    led.record("a", 0.6471, "0.647")
    led.record("b", 6.99749, "6.998", erratum="6.99749 rounds to 6.997")
    led.record("c", 1.0)
    led.record("d", 0.25, measured=True)
    led.record("e", 0.70, "0.66")
    led.record("f", 0.66, "0.66", erratum="claimed but wrong")
    led.record("g", 1.52, "1.59", mc_se=0.03)
    led.record("h", 0.524, "0.5", mc_se=0.008)      # printed precision (0.05) is wider
    status = {k: e.status for k, e in led.entries.items()}
    assert status == {"a": "agrees", "b": "erratum", "c": "new", "d": "measured",
                      "e": "DISAGREES", "f": "DISAGREES", "g": "agrees",
                      "h": "agrees"}
    assert "3 x Monte-Carlo" in led.entries["g"].tolerance_basis
    assert led.entries["h"].tolerance == 0.05
    assert len(led.problems()) == 2


def test_a_key_is_recorded_once_and_values_are_finite():
    led = Ledger("t", glue=False)
    led.record("a", 1.0)
    with pytest.raises(KeyError):
        led.record("a", 2.0)
    with pytest.raises(ValueError):
        led.record("nan", float("nan"))


def test_statuses_are_an_enum_with_the_json_strings():
    """The JSON keeps the plain strings the build and the tests read."""
    led = Ledger("t", glue=False)
    led.record("a", 0.6471, "0.647")
    led.claim("b", 0.42, "<", 1.0, says="correlated noise pulls NIS below m")
    data = json.loads(led.to_json())
    assert [e["status"] for e in data["entries"]] == ["agrees", "holds"]
    assert led.entries["a"].status is Status.AGREES
    assert set(STATUSES) == {"agrees", "erratum", "new", "measured", "holds", "DISAGREES",
                             "exact abscissae", "last digit", "other draw", "reconstructed"}


def test_tolerance_step():
    """Printed precision, widened (never narrowed) by Monte-Carlo noise, or stated."""
    assert tolerance_for("0.647") == Tolerance(0.647, 0.0005, DEFAULT_BASIS)
    t = tolerance_for("1.59", mc_se=0.03)
    assert math.isclose(t.tolerance, 0.09) and "3 x Monte-Carlo" in t.basis
    assert tolerance_for("0.5", mc_se=0.008).tolerance == 0.05
    assert tolerance_for("100", tol=50.0, tol_basis="one significant figure") == \
        Tolerance(100.0, 50.0, "one significant figure")


def test_status_step():
    band = Tolerance(0.647, 0.0005, DEFAULT_BASIS)
    assert decide(0.6471, band)[0] is Status.AGREES
    assert decide(0.70, band)[0] is Status.DISAGREES
    assert decide(0.70, band, erratum="the lesson rounds wrongly")[0] is Status.ERRATUM
    assert decide(0.6471, band, erratum="claimed but wrong")[0] is Status.DISAGREES
    assert decide(1.0)[0] is Status.NEW
    assert decide(1.0, band, measured=True)[0] is Status.MEASURED


@pytest.mark.parametrize("value, op, ref, holds", [
    (0.42, "<", 1.0, True), (1.0, "<", 1.0, False), (1.0, "<=", 1.0, True),
    (0.021, ">", 0.05, False), (3.0, ">=", 3.0, True), (0.0, "==", 0.0, True),
    (1e-9, "==", 0.0, False),
])
def test_a_claim_holds_exactly_when_its_comparison_does(value, op, ref, holds):
    led = Ledger("t", glue=False)
    led.claim("c", value, op, ref, says="the words of the claim")
    assert led.entries["c"].status is (Status.HOLDS if holds else Status.DISAGREES)
    entry = json.loads(led.to_json())["entries"][0]
    assert bool(verdict_errors("t:c", entry)) is (not holds)


def test_a_monte_carlo_claim_must_hold_by_its_margin():
    """0.95 < 1 holds, but not if 3 standard errors of 0.02 could carry it past 1."""
    led = Ledger("t", glue=False)
    led.claim("ok", 0.95, "<", 1.0, says="below one", mc_se=0.01)
    led.claim("noisy", 0.95, "<", 1.0, says="below one", mc_se=0.02)
    assert led.entries["ok"].status is Status.HOLDS
    assert led.entries["noisy"].status is Status.DISAGREES
    assert led.entries["noisy"].claim_margin == pytest.approx(0.06)


def test_a_refuted_claim_of_the_lesson_is_an_erratum_only_if_it_fails():
    led = Ledger("t", glue=False)
    led.claim("convicts", 0.021, ">", 0.05, says="eight samples cannot convict",
              erratum="under the Gaussian null the tail is 0.021, below 0.05")
    led.claim("wrongly", 0.30, ">", 0.05, says="eight samples cannot convict",
              erratum="this erratum is itself wrong")
    assert led.entries["convicts"].status is Status.ERRATUM
    assert led.entries["wrongly"].status is Status.DISAGREES
    entries = json.loads(led.to_json())["entries"]
    assert verdict_errors("t:convicts", entries[0]) == []
    assert verdict_errors("t:wrongly", entries[1])


def test_claims_need_words_and_a_known_comparison():
    led = Ledger("t", glue=False)
    with pytest.raises(ValueError):
        led.claim("a", 1.0, "<", 2.0, says="")
    with pytest.raises(ValueError):
        led.claim("b", 1.0, "~", 2.0, says="roughly")
    with pytest.raises(ValueError):
        led.claim("c", 1.0, "==", 1.0, says="equal", mc_se=0.1)
    assert ClaimTest(">", 0.0).holds(1.0)


def test_the_audit_catches_a_status_the_numbers_do_not_support():
    """The re-derivation used on the built ledgers can fail: a forged 'agrees'."""
    led = Ledger("t", glue=False)
    led.record("a", 0.70, "0.647", erratum="the lesson is wrong here")
    entry = json.loads(led.to_json())["entries"][0]
    assert verdict_errors("t:a", entry) == []
    entry["status"] = "agrees"
    assert verdict_errors("t:a", entry)
    forged = dict(entry, status="holds")
    assert verdict_errors("t:a", forged)
