"""``python -m grader selftest``: is the grader healthy?

Grades each lab's reference solution (must score full marks) and its student
stub (must score zero).  The stub is ``labs/<lab>/`` when this checkout has
it; otherwise one is made here the way the course's generator makes it --
every ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region (or, failing
that, every public function body) becomes ``raise NotImplementedError``.
"""

from __future__ import annotations

import ast
import re
import shutil
import tempfile
from pathlib import Path

from .runner import HERE, LABS, GraderError, Options, grade

ROOT = HERE.parent


def make_stub(solution_pkg: Path, dest: Path, lab: str) -> Path:
    """Write a stub of ``solution_pkg`` to ``dest/<lab>/`` and return ``dest``."""
    out = dest / lab
    out.mkdir(parents=True)
    for src in solution_pkg.rglob("*.py"):
        text = src.read_text()
        target = out / src.relative_to(solution_pkg)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(_stub_source(text))
    return dest


_REGION = re.compile(r"^(?P<indent>[ \t]*)### BEGIN SOLUTION\n.*?^[ \t]*### END SOLUTION\n",
                     re.S | re.M)


def _stub_source(text: str) -> str:
    if "### BEGIN SOLUTION" in text:
        return _REGION.sub(lambda m: f"{m['indent']}raise NotImplementedError\n", text)
    tree = ast.parse(text)
    lines = text.splitlines(keepends=True)
    cuts = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            body = node.body
            start = body[1] if (len(body) > 1 and isinstance(body[0], ast.Expr)
                                and isinstance(body[0].value, ast.Constant)) else body[0]
            if start is body[0] and isinstance(body[0], ast.Expr) and len(body) == 1:
                continue
            cuts.append((start.lineno, node.end_lineno, start.col_offset))
    for a, b, col in sorted(cuts, reverse=True):
        lines[a - 1:b] = [" " * col + "raise NotImplementedError\n"]
    return "".join(lines)


def run_selftest(labs=None, unsafe=False) -> int:
    labs = labs or [lab for lab in LABS if (ROOT / "labsolutions" / lab / lab / "__init__.py").exists()]
    ok = True
    opts = Options(student_id="selftest", unsafe_no_sandbox=unsafe)
    tmp = Path(tempfile.mkdtemp(prefix="grader-selftest-"))
    try:
        for lab in labs:
            sol = ROOT / "labsolutions" / lab
            stub = ROOT / "labs" / lab
            if not (stub / lab / "__init__.py").exists():
                stub = make_stub(sol / lab, tmp / f"stub-{lab}", lab)
            r_sol = grade(lab, sol, tmp / f"out-sol-{lab}", opts)
            r_stub = grade(lab, stub, tmp / f"out-stub-{lab}", opts)
            sol_ok = r_sol["max_score"] > 0 and r_sol["score"] == r_sol["max_score"]
            stub_ok = r_stub["score"] == 0
            ok &= sol_ok and stub_ok
            n = len(r_sol["tests"])
            print(f"{lab}: solution {r_sol['score']:g}/{r_sol['max_score']:g} "
                  f"[{'ok' if sol_ok else 'FAIL'}], stub {r_stub['score']:g}/"
                  f"{r_stub['max_score']:g} [{'ok' if stub_ok else 'FAIL'}], {n} lines")
            if not sol_ok:
                for t in r_sol["tests"]:
                    if t["status"] != "passed":
                        print(f"   solution failed: {t['name']}: {t['output'][:200]}")
    except GraderError as exc:
        print(f"selftest: the grader could not run: {exc}")
        ok = False
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("grader healthy" if ok else "grader NOT healthy")
    return 0 if ok else 1
