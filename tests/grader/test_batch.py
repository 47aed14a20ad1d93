"""Batch grading: parallel jobs, scores.csv, the nbgrader gradebook read back
with nbgrader's own API, skip/--force, one broken submission never stopping
the rest; and ``selftest`` (solutions full marks, stubs zero)."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import zipfile

import pytest
from helpers import ROOT, make_submission, write_submission

from course.labs import lab as lab_record


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "grader", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def batch_run(tmp_path_factory):
    from helpers import need_sandbox
    need_sandbox()
    root = tmp_path_factory.mktemp("batch")
    subs = root / "submissions"
    subs.mkdir()
    make_submission(subs / "alice", base="ref")
    make_submission(subs / "bob", base="stub")
    write_submission(subs / "carol", "import os\nos._exit(3)\n")          # dies at import
    (subs / "dave").mkdir()                                                  # no package at all
    with zipfile.ZipFile(subs / "erin.zip", "w") as zf:
        pkg = lab_record("nis_lab").package_dir
        for f in sorted(pkg.rglob("*.py")):
            zf.write(f, f"nis_lab/{f.relative_to(pkg).as_posix()}")
    out = root / "out"
    db = f"sqlite:///{root / 'gradebook.db'}"
    r = _cli("batch", "--lab", "nis_lab", str(subs), "--out", str(out), "--jobs", "2",
             "--gradebook", db, "--course-id", "estimation")
    return root, subs, out, db, r


def test_batch_grades_everyone(batch_run):
    root, subs, out, db, r = batch_run
    assert r.returncode == 0, r.stderr
    assert "ETA" in r.stderr                                  # the progress line
    rows = {row["student_id"]: row for row in csv.DictReader(open(out / "scores.csv"))}
    assert set(rows) == {"alice", "bob", "carol", "dave", "erin"}
    assert all(row["status"] == "graded" for row in rows.values())
    full = float(rows["alice"]["max_score"])
    assert float(rows["alice"]["score"]) == full == float(rows["erin"]["score"])
    for sid in ("bob", "carol", "dave"):
        assert float(rows[sid]["score"]) == 0.0
    for sid in rows:
        assert (out / sid / "results.json").is_file() and (out / sid / "feedback.md").is_file()


def test_gradebook_reads_back_with_nbgrader(batch_run):
    root, subs, out, db, r = batch_run
    from nbgrader.api import Gradebook
    alice = json.loads((out / "alice" / "results.json").read_text())
    with Gradebook(db, course_id="estimation") as gb:
        assignment = gb.find_assignment("nis_lab")
        nb = gb.find_notebook("nis_lab_autograder", "nis_lab")
        assert len(nb.grade_cells) == len(alice["tests"])
        scores = {s.student.id: (s.score, s.max_score)
                  for s in gb.assignment_submissions("nis_lab")}
        assert set(scores) == {"alice", "bob", "carol", "dave", "erin"}
        assert scores["alice"][0] == pytest.approx(alice["score"])
        assert scores["bob"][0] == 0.0
        t = alice["tests"][5]
        # the cell is the line's stable id, never its place
        assert t["extra_data"]["id"] == "public/test_nis_lab_checks.py::" \
            "test_wilson_hilferty_band"
        g = gb.find_grade(t["extra_data"]["id"], "nis_lab_autograder", "nis_lab", "alice")
        assert g.auto_score == pytest.approx(t["score"]) and g.needs_manual_grade is False
        assert g.max_score == pytest.approx(t["max_score"])
        assert assignment.name == "nis_lab"


def test_rerun_skips_unless_forced(batch_run):
    root, subs, out, db, r = batch_run
    before = (out / "alice" / "results.json").stat().st_mtime_ns
    r2 = _cli("batch", "--lab", "nis_lab", str(subs), "--out", str(out), "--no-progress")
    assert r2.returncode == 0, r2.stderr
    rows = {row["student_id"]: row for row in csv.DictReader(open(out / "scores.csv"))}
    assert {row["status"] for row in rows.values()} == {"skipped"}
    assert (out / "alice" / "results.json").stat().st_mtime_ns == before
    shutil.rmtree(subs / "dave")
    r3 = _cli("batch", "--lab", "nis_lab", str(subs), "--out", str(out), "--force",
              "--no-progress", "--jobs", "1")
    assert r3.returncode == 0, r3.stderr
    rows = {row["student_id"]: row for row in csv.DictReader(open(out / "scores.csv"))}
    assert rows["alice"]["status"] == "graded"
    assert (out / "alice" / "results.json").stat().st_mtime_ns != before


def test_selftest_passes(sandbox):
    r = _cli("selftest")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "grader healthy" in r.stdout
    for lab in ("nis_lab", "wls_lab", "irls_lab"):
        assert f"{lab}: solution" in r.stdout
