"""The drills page of the book, generated from the bank.

``record(led)`` puts every lesson row's computed answer (and the other numbers
the lesson printed for it) in the page's ledger, with the lesson's printed
value and, where the lesson is wrong, the erratum.  ``render(source)`` builds
the Markdown the page glues: each question visible, its answer and arithmetic
inside a dropdown.  The quiz and the page read the same bank, so they cannot
disagree.
"""

from __future__ import annotations

from .bank import BANK, SOURCES, Question

SOURCE_TITLES = {
    "numbers": "The order-of-magnitude drill",
    "constants": "Three constants, with their provenance",
    "practice": "The closed-book practice set (Chapter 4)",
    "rehearsal": "The rehearsal protocol's worked instantiations",
}


def ledger_key(q: Question, i: int) -> str:
    return q.id.replace("-", "_") + ("" if i == 0 else f"__{i}")


def record(led) -> dict:
    """Record every printed number of every row; returns {question id: [keys]}."""
    keys = {}
    for q in BANK:
        item = q.item()
        sol = item.solution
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
        item = q.item()
        sol = item.solution
        out.append(f"**{n}. {q.title}** ({q.where}) — {item.text}\n")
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
