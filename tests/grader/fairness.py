"""The fairness corpus: build its submissions, grade them in one batch per lab.

The submissions are described in ``fairness_<lab>.py`` (``CORRECT`` and
``WRONG``): source appended to a copy of the reference package, so each one
differs from the reference only where it says.  ``python tests/grader/fairness.py
OUT`` grades the whole corpus with whatever grader is checked out and writes
``OUT/<lab>.json`` (per submission: total, and per results line name -> score),
which is how the scores before and after a grader change are compared.
"""

from __future__ import annotations

import json
import shutil
import sys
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


def entries(lab: str) -> dict[str, dict[str, str]]:
    """name -> {module file: appended source}, the reference itself as ``"reference"``."""
    mod = SOURCES[lab]
    out: dict[str, dict[str, str]] = {"reference": {}}
    for group in (mod.CORRECT, mod.WRONG):
        for name, src in group.items():
            out[name] = src if isinstance(src, dict) else {"__init__.py": src}
    return out


def build(lab: str, root: Path) -> dict[str, Path]:
    """Every corpus submission of ``lab`` as a folder under ``root``: name -> folder."""
    subs = {}
    for name, patches in entries(lab).items():
        pkg = root / name / lab
        shutil.copytree(lab_record(lab).package_dir, pkg,
                        ignore=shutil.ignore_patterns("__pycache__"))
        for rel, src in patches.items():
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
        graded = grade_set(subs, work / "out", lab=lab, jobs=2, limits=Limits())
        table = {name: summary(g.results) for name, g in graded.items()}
        (out / f"{lab}.json").write_text(json.dumps(table, indent=1))
        for name, s in table.items():
            print(f"{lab:9s} {name:28s} {s['total']:6.2f} / {s['max']:g}")
