"""The fairness corpus: build its submissions, grade them in one batch per lab.

The submissions are described in ``fairness_<lab>.py``: ``CORRECT`` and ``WRONG`` hold
source appended to a copy of the reference package, so each one differs from the
reference only where it says; ``WHOLE`` names whole packages in
``fairness_pkgs/<lab>/<name>/``, written from the stub's docstrings alone (never from
the reference), each laid over a copy of the stub package as a student's edited stub
is (one may extend another: :func:`lay_package`); ``WHOLE_PATCHED`` holds correct
variants of those (name -> (whole package, {module file: appended source})),
``WHOLE_WRONG`` partly-wrong ones in the same form, ``KNOWN_BUGS`` the same for
correct ones that a grader bug still marks down.  ``python tests/grader/fairness.py
OUT`` grades the whole corpus with whatever grader is checked out and writes
``OUT/<lab>.json`` (per submission: total, and per results line name -> score),
which is how the scores before and after a grader change are compared.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import fairness_irls
import fairness_nis
import fairness_wls

from course.labs import lab as lab_record

SOURCES = {"nis_lab": fairness_nis, "wls_lab": fairness_wls, "irls_lab": fairness_irls}

#: Appended after a kernels.py change: the given kernel records are rebuilt from the
#: student's functions, as they are when the student's kernels.py defines them above.
_RECORDS = '''

import dataclasses as _dc

HUBER = _dc.replace(HUBER, rho=huber_rho, psi=huber_psi, weight=huber_weight)
CAUCHY = _dc.replace(CAUCHY, rho=cauchy_rho, psi=cauchy_psi, weight=cauchy_weight)
KERNELS.update({"huber": HUBER, "cauchy": CAUCHY})
'''


#: The whole packages, ``fairness_pkgs/<lab>/<name>/``.
PACKAGES = Path(__file__).with_name("fairness_pkgs")


@dataclass(frozen=True)
class Entry:
    """One corpus submission: a base package and source appended to some of its modules."""

    base: str | None                 # None: the reference; else a whole package's name
    patches: dict[str, str]


def _patches(src: str | dict[str, str]) -> dict[str, str]:
    return src if isinstance(src, dict) else {"__init__.py": src}


def correct(lab: str) -> list[str]:
    """The names of the corpus's correct submissions (the reference first)."""
    mod = SOURCES[lab]
    return ["reference", *mod.CORRECT, *mod.WHOLE, *mod.WHOLE_PATCHED]


def entries(lab: str) -> dict[str, Entry]:
    """name -> Entry for every submission of the corpus, the reference as ``"reference"``."""
    mod = SOURCES[lab]
    out: dict[str, Entry] = {"reference": Entry(None, {})}
    for group in (mod.CORRECT, mod.WRONG):
        for name, src in group.items():
            out[name] = Entry(None, _patches(src))
    for name in mod.WHOLE:
        out[name] = Entry(name, {})
    for group in (mod.WHOLE_PATCHED, mod.WHOLE_WRONG, mod.KNOWN_BUGS):
        for name, (base, src) in group.items():
            out[name] = Entry(base, _patches(src))
    names = ["reference", *mod.CORRECT, *mod.WRONG, *mod.WHOLE, *mod.WHOLE_PATCHED,
             *mod.WHOLE_WRONG, *mod.KNOWN_BUGS]
    assert len(names) == len(set(names)) == len(out), f"{lab}: a corpus name is used twice"
    return out


def lay_package(lab: str, name: str, pkg: Path) -> None:
    """Whole package ``name``'s files over ``pkg``.  A package that names another in its
    ``BASE`` file extends it: the base's files first, then its own, and each
    ``<module>.py.tail`` appended to the base's module (a variant written as the few
    functions it changes, not as a second copy of the rest)."""
    src = PACKAGES / lab / name
    if (src / "BASE").exists():
        lay_package(lab, (src / "BASE").read_text().strip(), pkg)
    for f in sorted(src.rglob("*")):
        rel = f.relative_to(src)
        if f.is_dir() or "__pycache__" in rel.parts or rel.name == "BASE":
            continue
        target = pkg / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if f.name.endswith(".py.tail"):
            module = target.with_name(f.name[: -len(".tail")])
            module.write_text(module.read_text() + "\n\n" + f.read_text())
        else:
            shutil.copyfile(f, target)


def build(lab: str, root: Path) -> dict[str, Path]:
    """Every corpus submission of ``lab`` as a folder under ``root``: name -> folder."""
    subs = {}
    skip = shutil.ignore_patterns("__pycache__")
    for name, entry in entries(lab).items():
        pkg = root / name / lab
        if entry.base is None:
            shutil.copytree(lab_record(lab).package_dir, pkg, ignore=skip)
        else:                        # the stub, then the student's files over it
            shutil.copytree(lab_record(lab).stub_dir, pkg, ignore=skip)
            lay_package(lab, entry.base, pkg)
        for rel, src in entry.patches.items():
            f = pkg / rel
            f.write_text(f.read_text() + "\n" + src + (_RECORDS if rel == "kernels.py" else ""))
        subs[name] = root / name
    return subs


def summary(results: dict) -> dict:
    """A results.json as {total, max, lines: {name: [score, max, status]}}."""
    return {"total": results["score"], "max": results["max_score"],
            "lines": {t["name"]: [t["score"], t.get("max_score", 0.0), t["status"]]
                      for t in results["tests"]}}


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    from helpers import grade_set

    from grader.limits import Limits

    out = Path(sys.argv[1])
    for lab in sys.argv[2:] or SOURCES:
        work = out / lab
        shutil.rmtree(work, ignore_errors=True)
        subs = build(lab, work / "subs")
        only = [n for n in os.environ.get("FAIRNESS_ONLY", "").split(",") if n]
        subs = {n: f for n, f in subs.items() if not only or n in only}
        # FAIRNESS_SLOW=1: start-up and budget limits for a machine too loaded for the
        # production ones (scores are the same unless a limit is what a line measures)
        limits = Limits(start_seconds=120, budget_seconds=300, cpu_seconds=300) \
            if os.environ.get("FAIRNESS_SLOW") else Limits()
        graded = grade_set(subs, work / "out", lab=lab, jobs=2, limits=limits)
        table = {name: summary(g.results) for name, g in graded.items()}
        (out / f"{lab}.json").write_text(json.dumps(table, indent=1))
        for name, s in table.items():
            print(f"{lab:9s} {name:28s} {s['total']:6.2f} / {s['max']:g}")
