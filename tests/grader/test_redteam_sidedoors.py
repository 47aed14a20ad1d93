"""The runtime side doors of issue 27 (items 17, 11, 4, 5): what a submission can make
the grader write, and what of it reaches the student or the instructor's log.

Each attack is graded end to end in both sandbox modes (a fresh sandbox, and a worker
forked from a warm zygote as root) with the short limits of the runtime red team.
"""

from __future__ import annotations

import re

import pytest
from helpers import make_submission
from runtime_attacks import FORGED, IMPORT_FORGER, LOG_FORGER
from test_redteam_runtime import RT

from grader.pipeline import Options, grade


def _graded(tmp_path, name, appended, mode, base="ref"):
    sub = make_submission(tmp_path / name, base=base, appended=appended)
    out = tmp_path / f"out-{name}"
    res = grade("nis_lab", sub, out, Options(student_id=name, limits=RT, zygote=mode)).results
    return res, (out / "feedback.md").read_text(), (out / "grader.log").read_text()


def _forged_lines(log: str) -> list[str]:
    """grader.log's lines on which the marker stands as if the log had written it: not
    quoted student output (``| ``) and not after an escaped newline of a message."""
    return [ln for ln in log.splitlines() if FORGED in ln and not ln.startswith("| ")
            and "\\n" not in ln.split(FORGED)[0]]


@pytest.mark.parametrize("source", [LOG_FORGER, IMPORT_FORGER], ids=["call", "import"])
def test_newlines_in_student_text_forge_no_log_line(mode, tmp_path, source):
    """Issue 27, item 17: a message or printout with newlines in it stays on its own
    line of grader.log, escaped; the forged "passed", "review:" and "grader error:"
    lines appear nowhere as lines."""
    _, _, log = _graded(tmp_path, "forger", source, mode)
    assert FORGED in log                                   # the attack reached the log
    assert _forged_lines(log) == []
    assert not re.search(rf"^(review|grader error): {FORGED}", log, re.M)
    assert "\r" not in log and "\u2028" not in log
