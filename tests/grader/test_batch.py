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


SLOW_IMPORT = "import time\ntime.sleep(6)\n"        # within the start limit, but slow


def test_ctrl_c_finishes_with_what_is_done(tmp_path):
    """A real SIGINT to the batch's whole process group, as a terminal's Ctrl-C sends it,
    once the first student is graded: no traceback, scores.csv and the gradebook hold what
    was graded, the rest are listed as interrupted (no zero that a rerun would skip), no
    sandbox is left, and the same command then grades the rest."""
    import os
    import signal
    import time

    from helpers import need_sandbox, wait_no_sandbox_processes
    need_sandbox()
    subs = tmp_path / "submissions"
    make_submission(subs / "alice", base="ref")
    make_submission(subs / "slow1", base="ref", appended="\n" + SLOW_IMPORT)
    make_submission(subs / "slow2", base="ref", appended="\n" + SLOW_IMPORT)
    out, db = tmp_path / "out", f"sqlite:///{tmp_path / 'gradebook.db'}"
    cmd = [sys.executable, "-m", "grader", "batch", "--lab", "nis_lab", str(subs), "--out",
           str(out), "--jobs", "1", "--gradebook", db]
    # SIGINT at its default in the child whatever this process inherited (a background
    # job's SIGINT is ignored, and Python then installs no handler of its own)
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        end = time.monotonic() + 300
        while not (out / "alice" / "results.json").exists():
            assert p.poll() is None and time.monotonic() < end, p.communicate()
            time.sleep(0.1)
        time.sleep(1.0)                                   # slow1 is in its sandbox by now
        os.killpg(p.pid, signal.SIGINT)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, stdout + stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert "2 submission(s) not graded" in stdout
    rows = {row["student_id"]: row for row in csv.DictReader(open(out / "scores.csv"))}
    assert rows["alice"]["status"] == "graded"
    assert float(rows["alice"]["score"]) == float(rows["alice"]["max_score"]) > 0
    for sid in ("slow1", "slow2"):
        assert rows[sid]["status"] == "interrupted" and "Ctrl-C" in rows[sid]["note"]
        assert not (out / sid / "results.json").exists()
    assert wait_no_sandbox_processes() == []
    from nbgrader.api import Gradebook
    with Gradebook(db) as gb:
        assert {s.student.id for s in gb.assignment_submissions("nis_lab")} == {"alice"}
    r = _cli(*cmd[3:], "--no-progress")                  # the same command, again
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 graded, 1 skipped" in r.stdout
    rows = {row["student_id"]: row for row in csv.DictReader(open(out / "scores.csv"))}
    assert {sid: row["status"] for sid, row in rows.items()} == \
        {"alice": "skipped", "slow1": "graded", "slow2": "graded"}
    assert float(rows["slow1"]["score"]) == float(rows["alice"]["max_score"])
