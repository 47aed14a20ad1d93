"""``python -m grader selftest``: is the grader healthy?

Grades each lab's reference solution (must score full marks) and a student
stub freshly made by the course's stub generator (``course.labs.stubs``, the
same that writes ``labs/<lab>/<lab>/``; must score zero).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from course.labs import LABS, Lab
from course.labs import lab as lab_record
from course.labs.stubs import generate

from .pipeline import GraderError, GradeResult, Options, grade

__all__ = ["write_stub", "run_selftest"]


def write_stub(lab: Lab, dest: Path) -> Path:
    """Write the generated stub of ``lab`` to ``dest/<lab>/`` and return ``dest``."""
    for rel, text in generate(lab.name).items():
        path = dest / lab.name / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return dest


def _line(lab: str, sol: GradeResult, stub: GradeResult, sol_ok: bool, stub_ok: bool) -> str:
    return (f"{lab}: solution {sol.score:g}/{sol.max_score:g} [{'ok' if sol_ok else 'FAIL'}], "
            f"stub {stub.score:g}/{stub.max_score:g} [{'ok' if stub_ok else 'FAIL'}], "
            f"{len(sol.tests)} lines")


def run_selftest(labs: list[str] | None = None, unsafe: bool = False) -> int:
    """0 when every lab's reference scores full marks and its stub zero, else 1."""
    chosen = [lab_record(name) for name in labs] if labs else list(LABS)
    opts = Options(student_id="selftest", unsafe_no_sandbox=unsafe)
    ok = True
    with tempfile.TemporaryDirectory(prefix="grader-selftest-") as tmp:
        tmp_path = Path(tmp)
        try:
            for lab in chosen:
                stub_dir = write_stub(lab, tmp_path / f"stub-{lab.name}")
                sol = grade(lab.name, lab.package_dir.parent, tmp_path / f"sol-{lab.name}", opts)
                stub = grade(lab.name, stub_dir, tmp_path / f"stub-out-{lab.name}", opts)
                sol_ok = sol.max_score > 0 and sol.score == sol.max_score
                stub_ok = stub.score == 0
                ok &= sol_ok and stub_ok
                print(_line(lab.name, sol, stub, sol_ok, stub_ok))
                for t in sol.tests if not sol_ok else []:
                    if t["status"] != "passed":
                        print(f"   solution failed: {t['name']}: {t['output'][:200]}")
        except GraderError as exc:
            print(f"selftest: the grader could not run: {exc}")
            ok = False
    print("grader healthy" if ok else "grader NOT healthy")
    return 0 if ok else 1
