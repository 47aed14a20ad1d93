"""Re-derive a ledger entry's verdict from its recorded numbers.

Shared by the test of the built book's ledgers and the tests of the ledger
module itself.  It trusts nothing but the numbers in the JSON: whether a
printed value is within its tolerance, whether a claim's comparison holds.
It deliberately does not import the ledger's own decision functions.
"""

from __future__ import annotations

import math
import operator

OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
       "==": operator.eq}
KNOWN = {"agrees", "erratum", "new", "measured", "holds", "DISAGREES",
         "exact abscissae", "last digit", "other draw", "reconstructed"}
# a "last digit" difference is at most two units of the last printed digit (4 half-units)
LAST_DIGIT_HALF_UNITS = 4


def within(computed: float, printed: float, tol: float, basis: str) -> bool:
    """|computed - printed| <= tol, or the same on log10 for an order of magnitude."""
    if basis == "log10":
        return computed > 0 and printed > 0 and abs(math.log10(computed / printed)) <= tol
    return abs(computed - printed) <= tol * (1 + 1e-9) + 1e-15 * abs(printed)


def claim_holds(e: dict) -> bool:
    """``computed op ref`` with the recorded margin to spare."""
    value, ref, margin = e["computed"], e["claim_ref"], e.get("claim_margin") or 0.0
    if e["claim_op"] in ("<", "<="):
        value = value + margin
    elif e["claim_op"] in (">", ">="):
        value = value - margin
    return OPS[e["claim_op"]](value, ref)


def verdict_errors(where: str, e: dict) -> list[str]:
    """Why entry ``e``'s status does not follow from its numbers (empty: it does)."""
    status = e["status"]
    if status not in KNOWN:
        return [f"{where}: unknown status {status!r}"]
    if not math.isfinite(e["computed"]):
        return [f"{where}: computed value is not finite"]
    if status == "DISAGREES":
        return [f"{where}: DISAGREES ({e['note']})"]
    reason_ok = len(e["note"].strip()) >= 10
    if e.get("claim_op"):                               # a claim decided by a comparison
        holds = claim_holds(e)
        if status == "holds":
            return [] if holds else [f"{where}: marked 'holds' but the comparison fails"]
        if status == "erratum":
            if holds:
                return [f"{where}: an erratum whose claim holds"]
            return [] if reason_ok else [f"{where}: an erratum needs its reason"]
        return [f"{where}: a claim cannot be {status!r}"]
    if status == "holds":
        return [f"{where}: 'holds' without a comparison to re-check"]
    if status in ("new", "measured"):
        if status == "new" and e["printed"] is not None:
            return [f"{where}: 'new' but the lesson printed {e['printed']!r}"]
        return []
    if status == "erratum" and e.get("claim"):          # lesson's words, refuted in the note
        if e["printed"] is not None or not reason_ok:
            return [f"{where}: a refuted claim takes no printed value and needs its reason"]
        return []
    if status in ("exact abscissae", "last digit", "other draw", "reconstructed"):
        return _explained_errors(where, e, reason_ok)
    ok = within(e["computed"], e["printed_value"], e["tolerance"], e["tolerance_basis"])
    if status == "agrees" and not ok:
        return [f"{where}: marked agrees but is outside tolerance"]
    if status == "erratum":
        if ok:
            return [f"{where}: an erratum that agrees with the lesson"]
        if not reason_ok:
            return [f"{where}: an erratum needs its reason"]
    return []


def _explained_errors(where: str, e: dict, reason_ok: bool) -> list[str]:
    """The four explained statuses: each needs a printed value, its reason, and its own check."""
    status = e["status"]
    if e["printed"] is None or e.get("claim"):
        return [f"{where}: {status!r} needs a printed value"]
    if not reason_ok:
        return [f"{where}: {status!r} needs its reason"]
    ok = within(e["computed"], e["printed_value"], e["tolerance"], e["tolerance_basis"])
    if status == "reconstructed":
        return [] if ok else [f"{where}: reconstructed but outside tolerance"]
    if ok:
        return [f"{where}: {status!r} but the values agree"]
    if status == "exact abscissae":
        alt = e.get("alt_value")
        if alt is None or not within(alt, e["printed_value"], e["tolerance"],
                                     e["tolerance_basis"]):
            return [f"{where}: the exact abscissae's value {alt!r} does not match the printed one"]
    if status == "last digit":
        if e["tolerance_basis"] != "half a unit in the last printed digit" or abs(
                e["computed"] - e["printed_value"]) > LAST_DIGIT_HALF_UNITS * e["tolerance"] * (
                1 + 1e-9):
            return [f"{where}: more than two units of the last digit apart"]
    return []
