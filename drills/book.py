"""The drills page of the book, generated from the bank.

``record(led)`` puts every row's computed answer in the page's ledger (key
:func:`answer_key`), and every number the lesson printed for a row (the
answer or one of its parts, key :func:`ledger_key`) with the lesson's printed
value and, where the lesson is wrong, the erratum.  The tests read the
answers back from the ledger the build wrote instead of solving every row
again.  ``render(source)`` builds
the Markdown the page glues: each question visible (with a link to the place
in Chapter 5 it comes from, :mod:`drills.sections`), its answer and arithmetic
inside a dropdown.  The quiz and the page read the same bank, so they cannot
disagree.
"""

from __future__ import annotations

from functools import cache

from .bank import BANK, SOURCES, Item, Question
from .sections import label

SOURCE_TITLES = {
    "numbers": "The order-of-magnitude drill",
    "constants": "Three constants, with their provenance",
    "practice": "The closed-book practice set (Chapter 4)",
    "rehearsal": "The rehearsal protocol's worked instantiations",
}


@cache
def _lesson_item(qid: str) -> Item:
    """Row ``qid`` with the lesson's parameters, solved once for the ledger and the page."""
    return next(q for q in BANK if q.id == qid).item()


def ledger_key(q: Question, i: int) -> str:
    """The ledger key of the i-th number the lesson printed for row ``q``."""
    return q.id.replace("-", "_") + ("" if i == 0 else f"__{i}")


def answer_key(q: Question) -> str:
    """The ledger key of row ``q``'s computed answer (the value the page shows)."""
    return q.id.replace("-", "_") + "__answer"


def record(led) -> dict:
    """Record every row's answer and every printed number; returns {question id: [keys]}."""
    keys = {}
    for q in BANK:
        item = _lesson_item(q.id)
        sol = item.solution
        led.at(f"{q.where} ({q.id})").record(answer_key(q), sol.value, what=f"answer: {q.title}")
        keys[q.id] = []
        for i, pr in enumerate(q.printed):
            value = sol.value if not pr.part else sol.parts[pr.part]
            key = ledger_key(q, i)
            extra = {}
            if pr.mc_se:
                extra["mc_se"] = sol.parts[pr.mc_se] / pr.scale
            tol, basis = pr.tolerance()
            led.at(f"{q.where} ({q.id})").record(
                key, value / pr.scale, pr.text, what=pr.what or q.title, unit=pr.unit,
                erratum=pr.erratum, tol=tol, tol_basis=basis, **extra)
            keys[q.id].append(key)
    return keys


def has_erratum(q: Question) -> bool:
    return any(p.erratum for p in q.printed)


def render(source: str, errata_link: str = "errata.md") -> str:
    """Markdown for one section: question, then a dropdown with the answer."""
    if source not in SOURCES:
        raise KeyError(source)
    out = []
    n = 0
    for q in BANK:
        if q.source != source:
            continue
        n += 1
        item = _lesson_item(q.id)
        sol = item.solution
        lab = label(q.where)
        where = q.where if lab is None else f"{{ref}}`{q.where} <{lab}>`"
        out.append(f"**{n}. {q.title}** ({where}) — {item.text}\n")
        body = [f"**{q.show(sol.value)}**", "", sol.arithmetic, "",
                f"*Judged:* {item.rule.describe()}; known within {q.target_s:.0f} s."]
        if q.convention:
            body += ["", f"*Convention:* {q.convention}"]
        printed = ", ".join(f"{p.text}{(' ' + p.unit) if p.unit else ''}" for p in q.printed
                            if not p.part)
        if printed:
            body += ["", f"*The lesson printed:* {printed}."]
        if has_erratum(q):
            body += ["", f"*Erratum:* {q.erratum} See [Errata]({errata_link})."]
        out.append(":::{dropdown} Answer\n" + "\n".join(body) + "\n:::\n")
    return "\n".join(out)
