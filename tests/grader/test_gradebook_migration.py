"""A term in which the hidden suite changes: a class graded, then a hidden test added, one
removed and one re-weighted, and the class graded again -- in plain ``--gradebook`` mode
and in ``--nbgrader-course`` mode, read back with nbgrader's own API and ``export``.

On the code before stable ids this crashed on the second batch (``nbgrader.api.
MissingEntry: No such grade``: the cells were named by place, ``test-2.35``, and the
added test moved every later one), left the old maximum in the gradebook, and a TA's
manual score stayed on a cell that now meant another test.

The suite used is a copy of nis_lab's real hidden suite (``grader.pipeline.suite_dir``
pointed at it; the batch's job processes are forked, so they see the same), edited as an
instructor would edit it.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from helpers import PARTLY_WRONG, ROOT, make_submission

SUITE = ROOT / "grader" / "suites" / "nis_lab"
NB, AID = "nis_lab_autograder", "nis_lab"
ADDED = "hidden/nis-one-metre"                                   # an explicit id=
REMOVED = "hidden/test_lesson_numbers.py::test_drill_gate"
REWEIGHTED = "hidden/test_contract.py::test_nis_shapes"          # 1 -> 3 points
KEPT = "hidden/test_contract.py::test_whiten_shapes"            # unchanged
ADDED_TEST = '''
import pytest

from grader.harness import expect_scalar


@pytest.mark.grade(points=2, timeout=10, id="nis-one-metre",
                   fail="nis(): one metre against a half-metre sigma is 4")
def test_one_metre(student):
    """nis(): an innovation of 1 m with sigma = 0.5 m gives 4"""
    expect_scalar(student.nis(1.0, 0.25), 4.0)
'''


def _limits():
    from grader.limits import Limits
    # generous: what is tested is the gradebook, not the deadlines, on a loaded machine
    return Limits(start_seconds=180.0, budget_seconds=300.0, test_seconds=120.0,
                  call_seconds=60.0, cpu_seconds=300)


def _suites(root: Path) -> tuple[Path, Path]:
    """(v1, v2): the real suite, and the same with a test added, one removed, one
    re-weighted."""
    # not named nis_lab: a package of the lab's name would be imported as the lab itself
    v1, v2 = root / "nis_suite_v1", root / "nis_suite_v2"
    for dest in (v1, v2):
        shutil.copytree(SUITE, dest, ignore=shutil.ignore_patterns("__pycache__"))
    (v2 / "test_added.py").write_text(ADDED_TEST)
    lesson = v2 / "test_lesson_numbers.py"
    chunks = lesson.read_text().split("\n\n\n")
    kept = [c for c in chunks if "def test_drill_gate(" not in c]
    assert len(kept) == len(chunks) - 1
    lesson.write_text("\n\n\n".join(kept))
    contract = v2 / "test_contract.py"
    old = '@pytest.mark.grade(points=1, timeout=10, fail="nis(): wrong return type or shape")'
    assert contract.read_text().count(old) == 1
    contract.write_text(contract.read_text().replace(old, old.replace("points=1", "points=3")))
    return v1, v2


@contextlib.contextmanager
def _suite(path: Path):
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("grader.pipeline.suite_dir", lambda lab: path)
        yield


def _quiet(fn, *args) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert fn(*args) == 0
    return out.getvalue()


def _plain(subs: Path, out: Path, db: str, suite: Path, force: bool) -> str:
    from grader.batch import BatchOptions, run_batch
    opts = BatchOptions(lab="nis_lab", submissions=subs, out=out, jobs=2, gradebook=db,
                        force=force, progress=False, limits=_limits())
    with _suite(suite):
        return _quiet(run_batch, opts)


def _course(root: Path, suite: Path, force: bool) -> str:
    from grader.__main__ import parser
    from grader.batch import BatchOptions
    from grader.nbgrader_course import run_course
    args = parser().parse_args(["batch", "--lab", "nis_lab", "--nbgrader-course", str(root),
                                "--no-progress", "--jobs", "2"] + (["--force"] * force))
    opts = replace(BatchOptions.from_args(args), limits=_limits())
    with _suite(suite):
        return _quiet(run_course, opts, args.nbgrader_course, args.assignment)


def _override(db: str, sid: str, cell: str, score: float) -> None:
    """What a TA does in the formgrader: a manual score on one cell."""
    from nbgrader.api import Gradebook
    with Gradebook(db) as gb:
        g = gb.find_grade(cell, NB, AID, sid)
        g.manual_score = score
        gb.db.commit()


def _book(db: str) -> dict:
    """What the gradebook holds, read with nbgrader's API: cells and their maxima, every
    student's manual scores, nbgrader's totals."""
    from nbgrader.api import Gradebook
    with Gradebook(db) as gb:
        nb = gb.find_notebook(NB, AID)
        cells = {c.name: c.max_score for c in nb.grade_cells}
        manual, totals, flagged = {}, {}, {}
        for sub in gb.notebook_submissions(NB, AID):
            sid = sub.student.id
            manual[sid] = {g.name: g.manual_score for g in sub.grades
                           if g.manual_score is not None}
            flagged[sid] = {g.name for g in sub.grades if g.needs_manual_grade}
            totals[sid] = (gb.find_submission(AID, sid).score, sub.max_score,
                           len(sub.grades))
        return {"cells": cells, "max": nb.max_score, "manual": manual, "totals": totals,
                "flagged": flagged}


def _lines(res: dict) -> dict[str, dict]:
    return {t["extra_data"]["id"]: t for t in res["tests"]}


def _expected_max(v1_results: dict) -> float:
    """The new maximum from the old results and the edits alone: + 2 (added), - the
    removed test's points, + 2 (the re-weighted test, 1 -> 3)."""
    old = _lines(v1_results)
    assert old[REWEIGHTED]["max_score"] == 1.0
    return v1_results["max_score"] + 2.0 - old[REMOVED]["max_score"] + 2.0


# --------------------------------------------------------------------------
# plain --gradebook mode
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plain_term(tmp_path_factory):
    from helpers import need_sandbox
    need_sandbox()
    root = tmp_path_factory.mktemp("term")
    v1, v2 = _suites(root)
    subs, out = root / "submissions", root / "out"
    make_submission(subs / "alice", base="ref")
    make_submission(subs / "bob", base="stub")
    make_submission(subs / "carol", base="ref", appended=PARTLY_WRONG)
    db = f"sqlite:///{root / 'gradebook.db'}"
    first = _plain(subs, out, db, v1, force=False)
    v1_results = {s: json.loads((out / s / "results.json").read_text())
                  for s in ("alice", "bob", "carol")}
    _override(db, "alice", KEPT, 0.5)         # the TA docks half a point of alice's
    _override(db, "bob", REWEIGHTED, 1.0)     # and gives bob the point he lacked
    _override(db, "carol", REMOVED, 1.5)      # on the test that will be removed
    make_submission(subs / "dave", base="ref")                 # hands in after the change
    added_only = _plain(subs, out, db, v2, force=False)
    between = _book(db)
    regraded = _plain(subs, out, db, v2, force=True)
    return dict(root=root, out=out, db=db, first=first, added_only=added_only,
                between=between, regraded=regraded, v1=v1_results, book=_book(db))


def _res(term, sid):
    return json.loads((term["out"] / sid / "results.json").read_text())


def test_a_test_added_without_regrading_crashes_nothing(plain_term):
    """The batch after the change grades only dave: the others keep their old results,
    get the new cell (0, flagged for grading) and are listed as stale."""
    text, book = plain_term["added_only"], plain_term["between"]
    assert "1 graded, 3 skipped" in text
    assert f"new test {ADDED}" in text and f"test {REMOVED} is no longer" in text
    assert f"{REWEIGHTED} re-weighted 1 -> 3" in text
    assert "alice, bob, carol" in text and "regrade them with --force" in text
    assert set(book["totals"]) == {"alice", "bob", "carol", "dave"}
    for sid in ("alice", "bob", "carol"):
        assert ADDED in book["flagged"][sid]           # nobody's grade yet
        assert book["totals"][sid][2] == len(book["cells"])   # a grade for every cell
    assert book["flagged"]["dave"] == set()
    # alice passed the re-weighted test at 1 point: her fraction (1) of the new 3
    assert book["totals"]["alice"][0] == pytest.approx(
        plain_term["v1"]["alice"]["score"] - 0.5 - 2.0 + 2.0)   # -0.5 TA, -2 removed, +2


def test_after_the_regrade_the_cells_are_the_suites(plain_term):
    book, alice = plain_term["book"], _res(plain_term, "alice")
    lines = _lines(alice)
    assert set(book["cells"]) == set(lines)            # nothing stale, nothing missing
    for cell, top in book["cells"].items():
        assert top == lines[cell]["max_score"], cell
    assert REMOVED not in book["cells"] and book["cells"][ADDED] == 2.0
    assert book["cells"][REWEIGHTED] == 3.0
    assert book["max"] == pytest.approx(_expected_max(plain_term["v1"]["alice"]))
    assert alice["score"] == alice["max_score"] == pytest.approx(book["max"])   # full marks
    assert "another version of the suite" not in plain_term["regraded"]


def test_overrides_stay_on_their_tests(plain_term):
    book = plain_term["book"]
    assert book["manual"]["alice"] == {KEPT: 0.5}
    assert book["manual"]["bob"] == {REWEIGHTED: 1.0}
    assert book["manual"]["carol"] == {}
    assert book["manual"]["dave"] == {}
    # the removed test's override is reported, never moved to another cell
    assert "carol's manual score 1.5" in plain_term["added_only"]
    assert REMOVED in plain_term["added_only"]
    full = book["max"]
    assert book["totals"]["alice"][0] == pytest.approx(full - 0.5)     # nbgrader's total
    assert book["totals"]["dave"][0] == pytest.approx(full)
    bob = _res(plain_term, "bob")
    assert book["totals"]["bob"][0] == pytest.approx(
        bob["score"] - _lines(bob)[REWEIGHTED]["score"] + 1.0)
    assert book["flagged"] == {s: set() for s in ("alice", "bob", "carol", "dave")}


def test_ids_are_the_same_in_results_log_and_gradebook(plain_term):
    alice = _res(plain_term, "alice")
    log = (plain_term["out"] / "alice" / "grader.log").read_text()
    for cell in plain_term["book"]["cells"]:
        if cell.startswith(("hidden/", "public/")):
            assert f"  {cell}" in log, cell
    assert [t["number"] for t in alice["tests"]][-1] == "3.1"   # places stay for Gradescope
    assert len({t["extra_data"]["id"] for t in alice["tests"]}) == len(alice["tests"])


# --------------------------------------------------------------------------
# --nbgrader-course mode, and nbgrader export
# --------------------------------------------------------------------------

def _export(course: Path) -> dict[str, dict[str, str]]:
    bindir = str(Path(sys.executable).parent)
    env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get("PATH", ""))
    r = subprocess.run([sys.executable, "-m", "nbgrader", "export"], cwd=course, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return {row["student_id"]: row for row in csv.DictReader(open(course / "grades.csv"))}


@pytest.fixture(scope="module")
def course_term(tmp_path_factory):
    from helpers import need_sandbox
    need_sandbox()
    root = tmp_path_factory.mktemp("course-term")
    v1, v2 = _suites(root / "suites")
    course = root / "course"
    (course / "submitted").mkdir(parents=True)
    make_submission(course / "submitted" / "alice" / "nis_lab", base="ref")
    make_submission(course / "submitted" / "carol" / "nis_lab", base="ref",
                    appended=PARTLY_WRONG)
    db = f"sqlite:///{course / 'gradebook.db'}"
    _course(course, v1, force=False)
    v1_alice = json.loads((course / "autograded" / "alice" / "nis_lab" /
                           "results.json").read_text())
    _override(db, "alice", KEPT, 0.25)
    _override(db, "carol", REMOVED, 2.0)
    text = _course(course, v2, force=True)
    return dict(course=course, db=db, text=text, v1_alice=v1_alice, book=_book(db))


def test_course_mode_migrates_and_exports(course_term):
    book, text = course_term["book"], course_term["text"]
    assert "2 graded, 0 skipped, 0 grader errors" in text
    assert f"new test {ADDED}" in text and "carol's manual score 2.0" in text
    assert book["manual"] == {"alice": {KEPT: 0.25}, "carol": {}}
    assert REMOVED not in book["cells"] and book["cells"][REWEIGHTED] == 3.0
    full = _expected_max(course_term["v1_alice"])
    assert book["max"] == pytest.approx(full)
    rows = _export(course_term["course"])
    assert float(rows["alice"]["max_score"]) == pytest.approx(full)
    assert float(rows["alice"]["score"]) == pytest.approx(full - 0.75)
    carol = json.loads((course_term["course"] / "autograded" / "carol" / "nis_lab" /
                        "results.json").read_text())
    assert float(rows["carol"]["score"]) == pytest.approx(carol["score"])
    assert _lines(carol)[ADDED]["status"] == "failed"       # nis() is off by 1 %


def test_cell_names_fit_nbgraders_column_and_stay_distinct():
    from grader.gradebook import CELL_NAME_MAX, cell_name
    long_a = {"extra_data": {"id": "hidden/test_x.py::test_" + "a" * 200 + "[1]"}}
    long_b = {"extra_data": {"id": "hidden/test_x.py::test_" + "a" * 200 + "[2]"}}
    names = {cell_name(long_a), cell_name(long_b)}
    assert len(names) == 2 and all(len(n) == CELL_NAME_MAX == 128 for n in names)
    assert cell_name({"extra_data": {"id": KEPT}}) == KEPT
    assert cell_name({"number": "2.12"}) == "test-2.12"      # results from before ids


def _line(number, score, top, ident=None):
    t = {"number": number, "score": score, "max_score": top, "tags": ["hidden"]}
    if ident is not None:
        t["extra_data"] = {"id": ident}
    return t


def test_a_gradebook_from_before_stable_ids_is_replaced_and_its_overrides_listed(tmp_path):
    """Cells named by place (test-2.1) give way to the stable ids on the first write of
    new results; a manual score on one is listed, never moved to a test it may not be."""
    from grader.gradebook import write_gradebook
    db = f"sqlite:///{tmp_path / 'gb.db'}"
    old = {"tests": [_line("2.1", 1.0, 1.0), _line("2.2", 0.0, 2.0)]}
    assert write_gradebook(db, "nis_lab", {"alice": old, "bob": old}).written == 2
    _override(db, "bob", "test-2.2", 1.5)
    new = {"tests": [_line("2.1", 1.0, 1.0, KEPT), _line("2.2", 2.0, 2.0, ADDED)],
           "extra_data": {"graded_at": "2026-12-25T00:00:00+00:00"}}
    done = write_gradebook(db, "nis_lab", {"alice": new, "bob": new})
    assert sorted(done.removed) == ["test-2.1", "test-2.2"]
    assert sorted(done.added) == sorted([KEPT, ADDED])
    assert [(d.student_id, d.cell, d.manual_score) for d in done.dropped] == \
        [("bob", "test-2.2", 1.5)]
    book = _book(db)
    assert book["cells"] == {KEPT: 1.0, ADDED: 2.0} and book["max"] == 3.0
    assert book["manual"] == {"alice": {}, "bob": {}}
    assert book["totals"]["bob"][0] == 3.0 and done.stale == []
