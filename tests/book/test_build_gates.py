"""The book build fails on a failing cell, stray stderr, a missing glue key, or a false claim;
and the apparatus the chapters use (numbered equations, figure references, citations,
exercises) renders.

Each case builds a small book with the course's own _config.yml and the same
flags as `make book` (-W -n --keep-going), and checks the exit status and the
warning that explains it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from background import Command, Job
from notebook_page import HEADER as NOTEBOOK_HEADER

from course.book.build import JB
from course.paths import ROOT

HEADER = NOTEBOOK_HEADER + "# Gate test\n\n"

LEDGER = ("```{code-cell} ipython3\nfrom course.book.ledger import Ledger\n"
          "led = Ledger('gate', 'Gate')\n"
          "led.claim('nis_mean', VALUE, '<', 1.0, says='correlated noise pulls NIS below m')\n"
          "led.publish()\n```\n\nMean NIS {glue:text}`nis_mean:.2f`.\n")

# The apparatus a chapter uses, as DEVELOPING.md shows it: a labelled display equation
# referenced with {eq}, a {math} block with a label, a named figure referenced with
# {numref}, a citation, an exercise with its solution in a dropdown.
APPARATUS = """
$$
S = H P H^\\mathsf{T} + R
$$ (eq-gate-s)

```{math}
:label: eq-gate-nis
\\mathrm{NIS} = y^\\mathsf{T} S^{-1} y
```

By {eq}`eq-gate-s` and {eq}`eq-gate-nis`, as {numref}`fig-gate-dot` shows {cite:p}`kalman1960`.

```{figure} dot.png
:name: fig-gate-dot

A single dot.
```

```{exercise} A gate exercise
:label: ex-gate

Compute it.
```

```{solution} ex-gate
:class: dropdown

It is computed.
```

```{bibliography}
```
"""
# a 1 x 1 PNG for the figure
DOT = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                    "1f15c4890000000d49444154789c6360606060000000050001a5f645400000"
                    "000049454e44ae426082")

CASES = {
    # a glued number, a claim that holds and the apparatus: the build passes
    "good": ("```{code-cell} ipython3\nfrom myst_nb import glue\nglue('x', 2.0, display=False)\n"
             "```\n\nx is {glue:text}`x:.1f`.\n\n" + LEDGER.replace("VALUE", "0.42") + APPARATUS,
             None),
    "failing_cell": ("```{code-cell} ipython3\nraise RuntimeError('boom')\n```\n",
                     "Executing notebook failed"),
    "stderr_output": ("```{code-cell} ipython3\nimport warnings\n"
                      "warnings.warn('numbers may be stale')\n```\n", "stderr was found"),
    "missing_glue_key": ("```{code-cell} ipython3\nfrom myst_nb import glue\n"
                         "glue('x', 2.0, display=False)\n```\n\nx is {glue:text}`y:.1f`.\n",
                         "No key 'y' found in glue data"),
    # the prose claims NIS falls; the computation says it rose: the build fails
    "claim_fails": (LEDGER.replace("VALUE", "1.37"), "does not square with its number"),
}


def _book(pages: dict[str, str]):
    """A job's ``prepare``: a small book of ``pages`` (name -> body; the first is the root),
    built as `make book` builds."""

    def prepare(scratch: Path) -> Command:
        book = scratch / "book"
        book.mkdir()
        shutil.copy(ROOT / "_config.yml", book / "_config.yml")
        (book / "book").mkdir()                          # the config names the bibliography
        shutil.copy(ROOT / "book" / "references.bib", book / "book" / "references.bib")
        names = list(pages)
        toc = f"format: jb-book\nroot: {names[0]}\n"
        if names[1:]:
            toc += "chapters:\n" + "".join(f"  - file: {n}\n" for n in names[1:])
        (book / "_toc.yml").write_text(toc)
        for name, body in pages.items():
            (book / f"{name}.md").write_text(HEADER + body)
        (book / "dot.png").write_bytes(DOT)
        return Command([*JB, "build", str(book), "-W", "-n", "--keep-going"], timeout=600)

    return prepare


SILENT = ["stderr_output", "missing_glue_key", "claim_fails"]
GOOD = Job("build a good page", _book({"page": CASES["good"][0]}), weight=10)
# on its own: a failing cell stops the build (raise_on_error), hiding later warnings
FAILING = Job("build a failing cell", _book({"failing_cell": CASES["failing_cell"][0]}),
              weight=5)
# one book, a page each: -W --keep-going reports them all
DEFECTS = Job("build three silent defects", _book(
    {"index": "Three pages, one defect each.\n"} | {case: CASES[case][0] for case in SILENT}),
    weight=10)


@pytest.mark.slow
@pytest.mark.background(GOOD.name)
def test_a_good_page_builds_and_shows_the_apparatus():
    proc = GOOD.result()
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    html = (proc.scratch / "book" / "_build" / "html" / "page.html").read_text()
    for needle in ('id="equation-eq-gate-s"', 'id="equation-eq-gate-nis"',
                   'href="#equation-eq-gate-s"', "(1)", "(2)",   # numbered, referenced
                   'href="#fig-gate-dot"', "Fig. 1",             # {numref}
                   'class="solution dropdown',                   # hidden solution
                   "Kalman"):                                    # the citation
        assert needle in html, f"the good page lacks {needle!r}"


def _fails_for(proc, case):
    """The build failed, and a warning line names both the defect and its page."""
    reason = CASES[case][1]
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if reason in ln]
    return proc.returncode != 0 and any(f"{case}.md" in ln for ln in lines)


@pytest.mark.slow
@pytest.mark.background(FAILING.name)
def test_a_failing_cell_fails_the_build():
    proc = FAILING.result()
    assert _fails_for(proc, "failing_cell"), proc.stdout[-3000:] + proc.stderr[-3000:]


@pytest.mark.slow
@pytest.mark.background(DEFECTS.name)
def test_each_silent_defect_fails_the_build():
    """Stray stderr, a missing glue key and a false claim, each warning on its own page."""
    proc = DEFECTS.result()
    missed = [case for case in SILENT if not _fails_for(proc, case)]
    assert not missed, f"not reported: {missed}\n" + proc.stdout[-3000:] + proc.stderr[-3000:]
