"""``python -m grader selftest``: is the grader healthy?

Grades each lab's reference solution (must score full marks) and a student
stub freshly made by the course's stub generator (``course.labs.stubs``, the
same that writes ``labs/<lab>/<lab>/``; must score zero).  For each line the reference
fails it prints the student's message and the reason grader.log holds for it (the error
of a check the grader could not complete: a test's own bug, such as a missing import).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from course.labs import LABS, Lab
from course.labs import lab as lab_record
from course.labs.stubs import generate

from .pipeline import GraderError, GradeResult, Options, grade

__all__ = ["write_stub", "run_selftest", "instructor_detail"]


def write_stub(lab: Lab, dest: Path) -> Path:
    """Write the generated stub of ``lab`` to ``dest/<lab>/`` and return ``dest``."""
    for rel, text in generate(lab.name).items():
        path = dest / lab.name / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return dest


def instructor_detail(out_dir: Path, test: dict) -> str:
    """The instructor-only detail grader.log holds for results line ``test`` (e.g.
    ``grader error NameError: name 'expect_scalar' is not defined``), or "".

    The student's message of a hidden check the grader could not complete says only
    that; the reason is logged beside the line's stable id, ``[...]`` at the line's end.
    """
    extra = test.get("extra_data") or {}
    tid = extra.get("id") if isinstance(extra, dict) else None
    log = out_dir / "grader.log"
    if not tid or not log.exists():
        return ""
    for line in log.read_text(encoding="utf-8", errors="replace").splitlines():
        fields = line.split()
        # "<seconds> s  <status> <score>/<points>  <id>  [reason: ...]  [[detail]]"
        if len(fields) >= 5 and fields[1] == "s" and fields[4] == tid:
            if line.endswith("]") and "  [" in line:
                return line[line.rindex("  [") + 3:-1]
            return ""
    return ""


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
                        why = instructor_detail(sol.out_dir, t)
                        if why:                 # e.g. the NameError of a test missing an import
                            print(f"      {why}")
        except GraderError as exc:
            print(f"selftest: the grader could not run: {exc}")
            ok = False
    print("grader healthy" if ok else "grader NOT healthy")
    return 0 if ok else 1
