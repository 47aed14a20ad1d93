"""The instructor guide's hidden-test example is a real file that grades (issue 26 item 4),
and ``selftest`` prints the error of a check it could not complete.

The guide's code block is taken from the page as it stands, written into a copy of
nis_lab's hidden suite (``grader.pipeline.suite_dir`` pointed at it), and the reference
and the stub are graded: the example's line, under its explicit stable id, gives the
reference its 2 points and the stub none.  The example as the guide had it (no import)
made selftest say only "could not complete this check"; now the NameError is printed.
"""

from __future__ import annotations

import contextlib
import io
import re
import shutil

from helpers import ROOT

GUIDE = ROOT / "book" / "instructor_guide.md"
SUITE = ROOT / "grader" / "suites" / "nis_lab"
EXAMPLE_ID = "hidden/nis-one-metre"


def guide_example() -> tuple[str, str]:
    """(the file name the guide says, the code block) of the guide's hidden-test example."""
    text = GUIDE.read_text(encoding="utf-8")
    section = text[text.index("## Adding a hidden test"):]
    name = re.search(r"This is a whole file, `grader/suites/nis_lab/(test_\w+\.py)`", section)
    block = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert name and block
    return name.group(1), block.group(1)


def _suite_with(tmp_path, name: str, code: str, package: str):
    # not named nis_lab: a package of the lab's name would be imported as the lab itself;
    # one name per test: pytest runs in this process, and a second suite of the same
    # package name would be served the first one's module from sys.modules
    dest = tmp_path / package
    shutil.copytree(SUITE, dest, ignore=shutil.ignore_patterns("__pycache__"))
    (dest / name).write_text(code)
    return dest


def _selftest(monkeypatch, suite) -> tuple[int, str]:
    from grader.selftest import run_selftest
    monkeypatch.setattr("grader.pipeline.suite_dir", lambda lab: suite)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = run_selftest(["nis_lab"])
    return code, out.getvalue()


def test_the_guides_example_is_a_complete_file():
    name, code = guide_example()
    compile(code, name, "exec")
    assert "import pytest" in code and "from grader.harness import expect_scalar" in code
    assert 'id="nis-one-metre"' in code


def test_the_guides_example_grades_the_reference_full_and_the_stub_zero(tmp_path, monkeypatch):
    from helpers import make_submission, need_sandbox

    from grader.pipeline import Options, grade
    need_sandbox()
    name, code = guide_example()
    suite = _suite_with(tmp_path, name, code, "nis_suite_guide")
    monkeypatch.setattr("grader.pipeline.suite_dir", lambda lab: suite)
    opts = Options(student_id="guide-example")
    ref = grade("nis_lab", make_submission(tmp_path / "ref"), tmp_path / "ref-out", opts)
    stub = grade("nis_lab", make_submission(tmp_path / "stub", base="stub"),
                 tmp_path / "stub-out", opts)
    line = {t["extra_data"]["id"]: t for t in ref.tests}[EXAMPLE_ID]
    assert (line["score"], line["max_score"], line["status"]) == (2, 2, "passed")
    assert ref.score == ref.max_score
    line = {t["extra_data"]["id"]: t for t in stub.tests}[EXAMPLE_ID]
    assert (line["score"], line["max_score"]) == (0, 2)
    assert EXAMPLE_ID in (tmp_path / "ref-out" / "grader.log").read_text()


def test_selftest_prints_the_error_of_a_check_it_could_not_complete(tmp_path, monkeypatch):
    from helpers import need_sandbox
    need_sandbox()
    name, code = guide_example()
    broken = code.replace("from grader.harness import expect_scalar\n", "")   # the old example
    assert broken != code
    code, said = _selftest(monkeypatch, _suite_with(tmp_path, name, broken, "nis_suite_broken"))
    assert code == 1 and "grader NOT healthy" in said, said
    assert "could not complete this check" in said
    assert "NameError" in said and "expect_scalar" in said, said


def test_instructor_detail_reads_the_line_of_its_id(tmp_path):
    from grader.selftest import instructor_detail
    (tmp_path / "grader.log").write_text(
        "# grader log (instructor only)\n"
        " 0.010 s  failed 0/2  hidden/other  reason: x  [grader error KeyError: 'a']\n"
        " 0.020 s  failed 0/2  hidden/nis-one-metre  reason: the grader could not complete "
        "this check  [grader error NameError: name 'expect_scalar' is not defined]\n"
        " 0.030 s  failed 0/1  hidden/plain  reason: wrong\n")
    line = {"extra_data": {"id": "hidden/nis-one-metre"}}
    assert instructor_detail(tmp_path, line) == (
        "grader error NameError: name 'expect_scalar' is not defined")
    assert instructor_detail(tmp_path, {"extra_data": {"id": "hidden/plain"}}) == ""
    assert instructor_detail(tmp_path, {"extra_data": {"id": "hidden/absent"}}) == ""
    assert instructor_detail(tmp_path / "nowhere", line) == ""


