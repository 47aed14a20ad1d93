"""The worked-number ledger.

Every number the prose shows that results from a computation goes through
:meth:`Ledger.record`; every statement about what a number *means* ("NIS
falls", "eight samples cannot convict", "the parts sum to the total") goes
through :meth:`Ledger.claim`.  A record

* glues the computed value (a plain Python ``float``) under a stable key, so the
  prose renders it with ``{glue:text}`key:.3f``` and never types it;
* registers the value the lesson printed, *as printed* (a string), with a
  tolerance that matches the printed precision -- half a unit in the last
  printed digit -- or, for a random quantity, a stated multiple of its
  Monte-Carlo standard error (:func:`tolerance_for`, the tolerance step);
* decides a :class:`Status` by comparing the two (:func:`decide`, the status
  step).

A claim records the number that decides it, the comparison (``"<"``,
``">="``, ...) and the reference it is compared with, so the ledger test can
re-derive whether it holds from the JSON alone.

The statuses (the JSON carries their string values):

``agrees``     the computed value is within tolerance of the printed one;
``erratum``    it is not (or a claim the lesson makes does not hold), and the
               entry carries a one-line reason (the Errata page lists these);
``new``        the lesson prints no such number (the course adds it);
``measured``   a machine measurement (a timing), never compared, not
               expected to repeat between builds;
``holds``      a claim the prose makes, and the number that decides it
               bears it out;
``DISAGREES``  a number outside tolerance, or a claim that does not hold, and
               nobody has explained why -- the build warns (``-W`` fails it)
               and the ledger test fails.

Four more statuses say that a difference from the lesson is *not* an error
of the lesson's (the Errata page counts them apart from the errata):

``exact abscissae``  the lesson computed with its generator's exact
               abscissae, and ``alt_value`` (the same computation on them) is
               within tolerance of the printed number; only the frozen
               listing's four-decimal x differ (``kind="exact abscissae"``);
``last digit`` the printed last digit differs by at most two units: a
               rounding straddle or a rounded intermediate carried forward
               (``kind="last digit"``);
``other draw`` a number read off a random draw the lesson does not publish,
               outside this course's draw (``kind="other draw"``);
``reconstructed`` a number that agrees, but only because the course
               inferred its construction from the lesson's own numbers, so the
               agreement is no evidence (``reconstructed="how"``).

Each carries its reason in the note, as an erratum does.

:meth:`Ledger.publish` (the last cell of a chapter) glues the whole ledger as
JSON; ``course.book.sphinxext`` collects it into ``_build/ledger/<chapter>.json``
and renders the Errata page from it.

Decide every entry by computing.  If the computed value disagrees with the
lesson, the code is not adjusted until it matches: either the computation is
wrong (fix the computation, for a reason you can state) or the lesson is
(write the erratum).
"""

from __future__ import annotations

import json
import math
import operator
import re
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any

__all__ = ["Ledger", "Entry", "Status", "Tolerance", "ClaimTest", "STATUSES", "CLAIM_OPS",
           "NOT_ERRORS", "LAST_DIGIT_UNITS",
           "parse_printed", "compare", "scientific", "tolerance_for", "decide"]


class Status(StrEnum):
    """The verdict on one ledger entry (its value is the string the JSON carries)."""

    AGREES = "agrees"
    ERRATUM = "erratum"
    NEW = "new"
    MEASURED = "measured"
    HOLDS = "holds"
    DISAGREES = "DISAGREES"
    EXACT_ABSCISSAE = "exact abscissae"
    LAST_DIGIT = "last digit"
    OTHER_DRAW = "other draw"
    RECONSTRUCTED = "reconstructed"


STATUSES = tuple(s.value for s in Status)
# explained differences that are not the lesson's errors (the ``kind=`` of a record)
NOT_ERRORS = (Status.EXACT_ABSCISSAE, Status.LAST_DIGIT, Status.OTHER_DRAW)
LAST_DIGIT_UNITS = 2      # a "last digit" difference is at most this many units of the last digit
DEFAULT_BASIS = "half a unit in the last printed digit"

_MINUS = "\u2212"
_NUMBER = re.compile(
    r"""^\s*
    (?P<sign>[-+\u2212])?\s*
    (?P<mant>(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d*)?|\.\d+)?     # 1,800 / 0.647 / 400
    \s*
    (?:(?:e|E)(?P<exp>[-+\u2212]?\d+)                           # 7.1e34
      |(?:\s*[x\u00d7]\s*)?10\s*\^\s*(?P<pow>[-+\u2212]?\d+)    # x10^35 / 10^35
    )?
    \s*$""",
    re.VERBOSE,
)


def _int(text: str) -> int:
    return int(text.replace(_MINUS, "-"))


def parse_printed(printed: str) -> tuple[float, float, str]:
    """Parse a number as the lesson printed it.

    Returns ``(value, tolerance, basis)``.  The tolerance is half a unit in the
    last printed digit, so ``"0.647"`` means ``[0.6465, 0.6475]``, ``"1,800"``
    means ``[1799.5, 1800.5]`` and ``"3.5e9"`` means ``[3.45e9, 3.55e9]``.  A
    bare power of ten such as ``"10^35"`` claims only an order of magnitude:
    its tolerance is half a decade, expressed on ``log10`` (basis
    ``"log10"``).

    >>> parse_printed("0.647")
    (0.647, 0.0005, 'half a unit in the last printed digit')
    >>> parse_printed("\u22120.100")[0]
    -0.1
    >>> parse_printed("10^35")
    (1e+35, 0.5, 'log10')
    """
    m = _NUMBER.match(printed)
    if not m or (m.group("mant") is None and m.group("pow") is None):
        raise ValueError(f"cannot read {printed!r} as a printed number")
    sign = -1.0 if m.group("sign") in ("-", _MINUS) else 1.0
    exp10 = 0
    if m.group("exp") is not None:
        exp10 = _int(m.group("exp"))
    elif m.group("pow") is not None:
        exp10 = _int(m.group("pow"))
    mant = m.group("mant")
    if mant is None:                                   # "10^35": a magnitude only
        return sign * 10.0 ** exp10, 0.5, "log10"
    digits = mant.replace(",", "")
    decimals = len(digits.split(".")[1]) if "." in digits else 0
    value = sign * float(digits) * 10.0 ** exp10
    tol = 0.5 * 10.0 ** (exp10 - decimals)
    return value, tol, DEFAULT_BASIS


_SUPERSCRIPT = str.maketrans("0123456789-", "\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076"
                                            "\u2077\u2078\u2079\u207b")


def scientific(value: float, decimals: int = 1) -> str:
    """``7.46e-36`` -> ``'7.5 × 10⁻³⁶'`` (mantissa with ``decimals`` decimals).

    >>> scientific(7.4651e-36, 1)
    '7.5 × 10⁻³⁶'
    >>> scientific(-604.2, 2)
    '\u22126.04 × 10²'
    """
    mant, exp = f"{value:.{decimals}e}".split("e")
    return f"{mant.replace('-', _MINUS)} \u00d7 10{str(int(exp)).translate(_SUPERSCRIPT)}"


def compare(computed: float, value: float, tol: float, basis: str) -> bool:
    """True when ``computed`` lies within ``tol`` of ``value`` on ``basis``."""
    if basis == "log10":
        if computed <= 0 or value <= 0:
            return False
        return abs(math.log10(computed) - math.log10(value)) <= tol
    # a hair of slack for binary floating point at the band's edge
    return abs(computed - value) <= tol * (1 + 1e-9) + 1e-15 * abs(value)



# ------------------------------------------------------------ the two steps
@dataclass(frozen=True)
class Tolerance:
    """What a printed number claims: its value and the band around it."""

    printed_value: float
    tolerance: float
    basis: str            # DEFAULT_BASIS, "log10", or a stated reason


def tolerance_for(printed: str, *, tol: float | None = None, tol_basis: str | None = None,
                  mc_se: float | None = None, mc_k: float = 3.0) -> Tolerance:
    """The tolerance step: the band a printed number is compared within.

    The printed precision (:func:`parse_printed`) unless ``mc_se`` widens it to
    ``mc_k`` Monte-Carlo standard errors (never narrower than the printed
    precision), or ``tol`` replaces it with a stated tolerance.

    >>> tolerance_for("1.59", mc_se=0.03).tolerance
    0.09
    >>> tolerance_for("0.5", mc_se=0.008).basis
    'half a unit in the last printed digit (wider than 3 x Monte-Carlo standard error, 0.024)'
    """
    value, ptol, basis = parse_printed(printed)
    if mc_se is not None:
        mc_tol = mc_k * float(mc_se)
        if mc_tol >= ptol:
            return Tolerance(value, mc_tol,
                             f"{mc_k:g} x Monte-Carlo standard error ({float(mc_se):.3g})")
        return Tolerance(value, ptol, f"{DEFAULT_BASIS} (wider than {mc_k:g} x Monte-Carlo "
                                      f"standard error, {mc_tol:.3g})")
    if tol is not None:
        return Tolerance(value, float(tol), tol_basis or "stated tolerance")
    return Tolerance(value, ptol, basis)


CLAIM_OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
             "==": operator.eq}


@dataclass(frozen=True)
class ClaimTest:
    """``value op ref``, required to hold by ``margin`` (Monte-Carlo noise, say).

    >>> ClaimTest("<", 1.0, margin=0.03).holds(0.95)
    True
    >>> ClaimTest("<", 1.0, margin=0.06).holds(0.95)
    False
    """

    op: str
    ref: float
    margin: float = 0.0

    def __post_init__(self):
        if self.op not in CLAIM_OPS:
            raise ValueError(f"claim comparison must be one of {sorted(CLAIM_OPS)}; "
                             f"got {self.op!r}")
        if not (math.isfinite(self.ref) and math.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"claim reference and margin must be finite, margin >= 0: {self}")
        if self.op == "==" and self.margin:
            raise ValueError("an equality claim is exact; state a tolerance as |a - b| < tol")

    def holds(self, value: float) -> bool:
        """True when ``value op ref`` holds with ``margin`` to spare."""
        if self.op in ("<", "<="):
            return CLAIM_OPS[self.op](value + self.margin, self.ref)
        if self.op in (">", ">="):
            return CLAIM_OPS[self.op](value - self.margin, self.ref)
        return value == self.ref

    def text(self, value: float) -> str:
        extra = f" by a margin of {self.margin:.3g}" if self.margin else ""
        return f"{value:.6g} {self.op} {self.ref:.6g}{extra}"


def decide(value: float, band: Tolerance | None = None, *, measured: bool = False,
           erratum: str | None = None, test: ClaimTest | None = None,
           refuted: bool = False, kind: Status | str | None = None,
           alt_value: float | None = None,
           reconstructed: str | None = None) -> tuple[Status, list[str]]:
    """The status step: a :class:`Status` and the notes that explain it.

    ``band`` is the printed number's tolerance (``None`` when the lesson
    printed none), ``test`` a claim's comparison, ``refuted`` a statement in
    words that ``erratum`` refutes.  An erratum whose numbers agree (or whose
    claim holds) is refused: it becomes ``DISAGREES``, as does an unexplained
    disagreement.

    >>> decide(0.6471, Tolerance(0.647, 0.0005, DEFAULT_BASIS))
    (<Status.AGREES: 'agrees'>, [])
    >>> decide(0.95, test=ClaimTest("<", 1.0))[0]
    <Status.HOLDS: 'holds'>

    ``kind`` turns an erratum into one of :data:`NOT_ERRORS` when its own check
    passes (``alt_value`` within the band for ``exact abscissae``; at most
    :data:`LAST_DIGIT_UNITS` units of the last digit for ``last digit``), and
    ``reconstructed`` marks an agreement that is no evidence:

    >>> band = Tolerance(0.570, 0.0005, DEFAULT_BASIS)
    >>> decide(0.5694, band, erratum="rounds to 0.569", kind="last digit")[0]
    <Status.LAST_DIGIT: 'last digit'>
    >>> decide(0.5620, band, erratum="rounds to 0.562", kind="last digit")[0]
    <Status.DISAGREES: 'DISAGREES'>
    """
    if reconstructed is not None:
        if band is None or erratum or kind:
            return Status.DISAGREES, ["'reconstructed' needs a printed value and no erratum"]
        if compare(value, band.printed_value, band.tolerance, band.basis):
            return Status.RECONSTRUCTED, [reconstructed]
        return Status.DISAGREES, ["marked reconstructed but the values disagree", reconstructed]
    if kind is not None:
        kind = Status(kind)
        if kind not in NOT_ERRORS:
            raise ValueError(f"kind must be one of {[k.value for k in NOT_ERRORS]}; got {kind!r}")
        if band is None or not erratum or test is not None or refuted:
            return Status.DISAGREES, [f"{kind.value!r} needs a printed value and its reason"]
        if compare(value, band.printed_value, band.tolerance, band.basis):
            return Status.DISAGREES, [f"marked {kind.value!r} but the values agree", erratum]
        if kind is Status.EXACT_ABSCISSAE and (alt_value is None or not compare(
                alt_value, band.printed_value, band.tolerance, band.basis)):
            return Status.DISAGREES, ["the exact abscissae do not give the printed value", erratum]
        if kind is Status.LAST_DIGIT and (band.basis != DEFAULT_BASIS or abs(
                value - band.printed_value) > 2 * LAST_DIGIT_UNITS * band.tolerance * (1 + 1e-9)):
            return Status.DISAGREES, [f"more than {LAST_DIGIT_UNITS} units of the last digit "
                                      "apart: not a last-digit difference", erratum]
        return kind, [erratum]
    if measured:
        return Status.MEASURED, []
    if refuted:
        return Status.ERRATUM, [erratum]
    if test is not None:
        ok = test.holds(value)
        if erratum:
            if ok:
                return Status.DISAGREES, ["marked as an erratum but the claim holds:",
                                          test.text(value) + ";", erratum]
            return Status.ERRATUM, [erratum]
        if ok:
            return Status.HOLDS, []
        return Status.DISAGREES, [f"the claim does not hold: {test.text(value)} is false"]
    if band is None:
        return Status.NEW, []
    ok = compare(value, band.printed_value, band.tolerance, band.basis)
    if erratum:
        if ok:
            return Status.DISAGREES, ["marked as an erratum but the values agree", erratum]
        return Status.ERRATUM, [erratum]
    return (Status.AGREES if ok else Status.DISAGREES), []


# ------------------------------------------------------------------- records
@dataclass
class Entry:
    key: str
    computed: float
    printed: str | None
    printed_value: float | None
    tolerance: float | None
    tolerance_basis: str | None
    status: Status
    note: str = ""
    unit: str = ""
    what: str = ""
    section: str = ""
    fmt: str = ""
    claim: str | None = None          # the words of a claim (the prose's or the lesson's)
    claim_op: str | None = None       # a claim's comparison: computed <op> claim_ref ...
    claim_ref: float | None = None
    claim_margin: float | None = None  # ... with this much to spare
    alt_value: float | None = None    # 'exact abscissae': the value the exact abscissae give
    extra: dict[str, Any] = field(default_factory=dict)


class Ledger:
    """The ledger of one chapter.

    Parameters
    ----------
    chapter : str
        Stable chapter id, e.g. ``"ch0"``; it names ``_build/ledger/ch0.json``.
    title : str
        Human title used on the Errata page.
    glue : bool
        Glue each value as it is recorded (the default).  Tests and scripts
        that only want the numbers pass ``False``.

    Examples
    --------
    >>> led = Ledger("t", glue=False)
    >>> led.record("band_hi", 1.4284, "1.428", what="97.5 % point / N")
    1.4284
    >>> led.claim("nis_falls", 0.42, "<", 1.0, says="correlated noise pulls NIS below m")
    0.42
    >>> [str(e.status) for e in led.entries.values()]
    ['agrees', 'holds']
    """

    def __init__(self, chapter: str, title: str = "", glue: bool = True):
        self.chapter = chapter
        self.title = title
        self._glue = glue
        self.entries: dict[str, Entry] = {}
        self.section = ""

    # -- recording -----------------------------------------------------
    def at(self, section: str) -> Ledger:
        """Set the section label attached to the entries that follow."""
        self.section = section
        return self

    def record(self, key: str, computed: Any, printed: str | None = None, *,
               what: str = "", unit: str = "", fmt: str = "",
               tol: float | None = None, tol_basis: str | None = None,
               mc_se: float | None = None, mc_k: float = 3.0,
               erratum: str | None = None, note: str = "", claim: str | None = None,
               measured: bool = False, sci: int | None = None, kind: str | None = None,
               alt_value: float | None = None, reconstructed: str | None = None,
               **extra: Any) -> float:
        """Register one computed number and glue it; returns it as a float.

        Parameters
        ----------
        key : str
            Stable identifier, used by the prose as ``{glue:text}`key:fmt```.
        computed : float-like
            The value this chapter computed (converted to a Python float).
        printed : str, optional
            The value exactly as the lesson printed it, in the same unit as
            ``computed`` (``"0.647"``, ``"1,800"``, ``"10^35"``).  ``None`` when
            the lesson prints no such number.
        what : str
            One line saying what the number is (shown on the Errata page).
        unit : str
            Unit of ``computed`` and ``printed`` (``"m"``, ``"B"``, ``"%"``).
        fmt : str
            Display format for the ledger pages, e.g. ``".3f"``.
        tol : float, optional
            Explicit tolerance instead of the printed precision; say why in
            ``tol_basis``.
        tol_basis : str, optional
            Why ``tol`` is the right tolerance (shown on the Errata page).
        mc_se : float, optional
            Monte-Carlo standard error of ``computed``: the tolerance becomes
            ``mc_k * mc_se`` (3 by default) or the printed precision,
            whichever is wider, and the basis says which.
        mc_k : float
            Standard errors in a Monte-Carlo tolerance.
        erratum : str, optional
            One-line reason the lesson's number is wrong.  Required for an
            entry that disagrees; forbidden (the test fails) for one that
            agrees.
        note : str
            Anything else worth saying on the ledger page.
        claim : str, optional
            The lesson's words, when what it gets wrong is a statement rather
            than a printed number ("assert the fraction is under 5 %").  Only
            with ``erratum``: ``computed`` is the evidence that refutes it.
            (A statement that can be decided by a comparison is better
            recorded with :meth:`claim`.)
        measured : bool
            A machine measurement such as a timing: glued but never compared.
        kind : {"exact abscissae", "last digit", "other draw"}, optional
            With ``erratum`` (the reason): the difference is explained and is
            not the lesson's error; the status is ``kind``, checked as
            :func:`decide` says.
        alt_value : float, optional
            For ``kind="exact abscissae"``: the value the exact abscissae give
            (it must match the printed number).
        reconstructed : str, optional
            The value agrees only because its construction was inferred from
            the lesson's numbers; how (status ``reconstructed``).
        sci : int, optional
            Also glue ``key_sci``, the value as ``7.5 × 10⁻³⁶`` with ``sci``
            decimals, for prose where ``e`` notation would read as code.
        **extra
            Stored with the entry, unread by the machinery.

        Returns
        -------
        float
            ``computed`` as a Python float.
        """
        value = self._check(key, computed)
        if claim is not None and (printed is not None or not erratum):
            raise ValueError(f"{key}: a claim in words needs an erratum and no printed value")
        band = None
        if printed is not None and not measured and claim is None:
            band = tolerance_for(printed, tol=tol, tol_basis=tol_basis, mc_se=mc_se, mc_k=mc_k)
        status, notes = decide(value, band, measured=measured, erratum=erratum,
                               refuted=claim is not None, kind=kind,
                               alt_value=None if alt_value is None else float(alt_value),
                               reconstructed=reconstructed)
        entry = Entry(key=key, computed=value, printed=printed,
                      printed_value=band.printed_value if band else None,
                      tolerance=band.tolerance if band else None,
                      tolerance_basis=band.basis if band else None, status=status,
                      note=" ".join(notes + ([note] if note else [])), unit=unit, what=what,
                      section=self.section, fmt=fmt, claim=claim,
                      alt_value=None if alt_value is None else float(alt_value),
                      extra=dict(extra))
        return self._add(entry, sci)

    def claim(self, key: str, computed: Any, op: str, ref: Any, *, says: str,
              what: str = "", unit: str = "", fmt: str = "", mc_se: float | None = None,
              mc_k: float = 3.0, erratum: str | None = None, note: str = "",
              sci: int | None = None, **extra: Any) -> float:
        """Register a claim about what a number means, with the number that decides it.

        The claim is the comparison ``computed op ref``; the build warns (and
        ``-W`` fails it) and the ledger test fails when it does not hold, so
        the prose and the computation cannot part.  Glues ``computed`` under
        ``key`` like :meth:`record`.

        Parameters
        ----------
        key : str
            Stable identifier (glued like a record).
        computed : float-like
            The number that decides the claim.
        op : {"<", "<=", ">", ">=", "=="}
            How it is compared with ``ref``.  ``"=="`` is exact (for counts);
            for "the same to eight decimals" claim ``abs(a - b) < 1e-8``.
        ref : float-like
            What it is compared with: a threshold, a critical value, zero.
        says : str
            The claim in words, as the prose makes it ("correlated
            measurement noise pulls mean NIS below m").
        mc_se : float, optional
            Monte-Carlo standard error of ``computed``: the claim must hold
            with ``mc_k * mc_se`` to spare.
        erratum : str, optional
            For a claim the *lesson* makes that does not hold: why.  The entry
            is then an erratum, and it is refused if the claim holds after all.
        what, unit, fmt, mc_k, note, sci, **extra
            As for :meth:`record`.

        Returns
        -------
        float
            ``computed`` as a Python float.
        """
        value = self._check(key, computed)
        if not says or not says.strip():
            raise ValueError(f"{key}: a claim needs its words (says=...)")
        margin = 0.0 if mc_se is None else mc_k * float(mc_se)
        test = ClaimTest(op, float(ref), margin)
        status, notes = decide(value, test=test, erratum=erratum)
        basis = None
        if margin:
            basis = f"holds by {mc_k:g} x Monte-Carlo standard error ({float(mc_se):.3g})"
        entry = Entry(key=key, computed=value, printed=None, printed_value=None,
                      tolerance=margin if margin else None, tolerance_basis=basis,
                      status=status, note=" ".join(notes + ([note] if note else [])),
                      unit=unit, what=what, section=self.section, fmt=fmt, claim=says,
                      claim_op=op, claim_ref=float(ref), claim_margin=margin, extra=dict(extra))
        return self._add(entry, sci)

    def _check(self, key: str, computed: Any) -> float:
        if key in self.entries:
            raise KeyError(f"ledger key {key!r} recorded twice in {self.chapter}")
        value = float(computed)
        if not math.isfinite(value):
            raise ValueError(f"ledger value {key!r} is not finite: {value!r}")
        return value

    def _add(self, entry: Entry, sci: int | None) -> float:
        self.entries[entry.key] = entry
        if self._glue:
            from myst_nb import glue
            glue(entry.key, entry.computed, display=False)
            if sci is not None:
                # the same value in a x10^k form for prose; the float stays the record
                glue(f"{entry.key}_sci", scientific(entry.computed, sci), display=False)
        return entry.computed

    def __getitem__(self, key: str) -> float:
        return self.entries[key].computed

    # -- output ----------------------------------------------------------
    def problems(self) -> list[str]:
        """One line per entry the build will warn about (status ``DISAGREES``)."""
        return [f"{e.key}: {e.note or f'computed {e.computed!r} vs printed {e.printed!r}'}"
                for e in self.entries.values() if e.status is Status.DISAGREES]

    def to_json(self) -> str:
        return json.dumps({"chapter": self.chapter, "title": self.title,
                           "entries": [asdict(e) for e in self.entries.values()]},
                          indent=1, sort_keys=False)

    def publish(self) -> None:
        """Glue the whole ledger (key ``__ledger__``) for the Sphinx extension."""
        from myst_nb import glue
        glue("__ledger__", self.to_json(), display=False)
