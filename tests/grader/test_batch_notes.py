"""What a batch tells the instructor: scores.csv's note for a penalised, a flagged and a
timed-out submission, the review list the batch ends with, grader.log's penalty findings
and failure reasons, each submission's hand-in time in a plain ``--gradebook`` (a
``--timestamps`` file, else the files' modification time), and every entry of the
submissions folder graded or listed with its reason (a dot-named one too)."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
from datetime import UTC, datetime

import pytest
from helpers import make_submission

from course.labs import lab as lab_record

PENALISED = '''

import numpy as _np
_nis_right = nis


def nis(y, S):
    _np.linalg.inv(_np.eye(2))          # an explicit inverse: the penalty
    return _nis_right(y, S)
'''
FLAGGED = '''

import numpy as _np
_float = getattr(_np, "flo" + "at64")   # a computed name: a review flag, no penalty
'''
SLOW = '''


def nis_band_wh(*args, **kwargs):
    while True:                          # never answers: every call runs out of time
        pass
'''
ALICE_AT = "2026-10-02 08:30:00 UTC"                      # nbgrader's own form
PEN_AT = datetime(2026, 10, 1, 12, 0, 0)                  # naive UTC


@pytest.fixture(scope="module")
def noted(tmp_path_factory):
    from helpers import need_sandbox
    need_sandbox()
    from grader.batch import BatchOptions, run_batch
    from grader.limits import Limits

    root = tmp_path_factory.mktemp("notes")
    subs = root / "submissions"
    make_submission(subs / "alice", base="ref")
    make_submission(subs / "pen", base="ref", appended=PENALISED)
    make_submission(subs / "flag", base="ref", appended=FLAGGED)
    make_submission(subs / "slow", base="ref", appended=SLOW)
    make_submission(subs / ".dotstudent", base="ref")      # a student's, whatever its name
    (subs / ".git").mkdir()                                 # not one
    stamp = PEN_AT.replace(tzinfo=UTC).timestamp()
    for dirpath, dirnames, filenames in os.walk(subs / "pen"):
        for name in dirnames + filenames + ["."]:
            os.utime(os.path.join(dirpath, name), (stamp, stamp))
    (root / "times.csv").write_text(f"student_id,timestamp\nalice,{ALICE_AT}\n"
                                    "nobody,2026-10-03 10:00:00 UTC\n")
    db = f"sqlite:///{root / 'gradebook.db'}"
    # a short call limit keeps the endless loop cheap; honest calls take milliseconds
    limits = Limits(start_seconds=120.0, call_seconds=3.0, budget_seconds=120.0,
                    test_seconds=60.0, cpu_seconds=300)
    opts = BatchOptions(lab="nis_lab", submissions=subs, out=root / "out", jobs=2,
                        gradebook=db, progress=False, limits=limits,
                        timestamps=root / "times.csv")
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert run_batch(opts) == 0
    rows = {r["student_id"]: r for r in csv.DictReader(open(root / "out" / "scores.csv"))}
    return dict(root=root, out=root / "out", db=db, text=text.getvalue(), rows=rows)


def _results(noted, sid):
    return json.loads((noted["out"] / sid / "results.json").read_text())


def test_notes_say_what_to_look_at(noted):
    rows = noted["rows"]
    penalty = lab_record("nis_lab").inverse_penalty * _results(noted, "alice")["max_score"]
    assert rows["alice"]["note"] == ""
    assert rows["pen"]["note"] == f"inverse penalty -{penalty:g} points"
    assert rows["flag"]["note"] == "flagged for review (1)"
    assert rows["slow"]["note"].startswith("timed out in ")
    slow = _results(noted, "slow")
    timed = [t for t in slow["tests"] if "timed-out" in t["tags"]]
    assert timed and all("nis_band_wh" in t["output"] or "time" in t["output"]
                         for t in timed)
    assert rows["slow"]["note"] == f"timed out in {len(timed)} test(s)"


def test_the_batch_ends_with_the_review_list(noted):
    lines = noted["text"].rstrip().splitlines()
    at = lines.index("to review (3):")
    assert lines[at + 1:] == [f"  {sid}: graded: {noted['rows'][sid]['note']}"
                              for sid in ("flag", "pen", "slow")]


def test_grader_log_has_penalty_findings_and_reasons(noted):
    log = (noted["out"] / "pen" / "grader.log").read_text()
    assert "inverse penalty: charged" in log
    assert any(ln.startswith("penalty: ") and "inv" in ln for ln in log.splitlines())
    slow_log = (noted["out"] / "slow" / "grader.log").read_text()
    failed = [ln for ln in slow_log.splitlines() if " failed " in ln and "(timed out)" in ln]
    assert failed and all("reason: " in ln for ln in failed)
    for t in _results(noted, "slow")["tests"]:
        if "timed-out" in t["tags"]:
            assert f"  {t['extra_data']['id']}  reason: " in slow_log


def test_hand_in_times(noted):
    from nbgrader.api import Gradebook
    with Gradebook(noted["db"]) as gb:
        when = {s.student.id: s.timestamp for s in gb.assignment_submissions("nis_lab")}
    assert when["alice"] == datetime(2026, 10, 2, 8, 30, 0)          # --timestamps
    assert when["pen"] == PEN_AT                                      # the folder's mtime
    assert "1 from --timestamps, 4 from the files' times" in noted["text"]
    assert "'nobody' is in" in noted["text"]


def test_a_bad_timestamps_file_stops_the_batch_before_grading(tmp_path):
    from grader.batch import read_timestamps
    from grader.pipeline import GraderError
    bad = tmp_path / "t.csv"
    bad.write_text("student_id,timestamp\nalice,2026-10-02 08:30:00\nbob,yesterday-ish\n")
    with pytest.raises(GraderError, match="line 3"):
        read_timestamps(bad)
    bad.write_text("student_id,timestamp\nalice,2026-10-02\nalice,2026-10-03\n")
    with pytest.raises(GraderError, match="repeated"):
        read_timestamps(bad)
    bad.write_text("student,when\nalice,2026-10-02\n")
    with pytest.raises(GraderError, match="columns"):
        read_timestamps(bad)
    bad.write_text("student_id,timestamp\nalice,2026-10-02 10:00:00 NOWHERE\n")
    with pytest.raises(GraderError, match="line 2"):       # never silently taken as UTC
        read_timestamps(bad)
    bad.write_text("student_id,timestamp\nalice,2026-10-02 10:00:00+02:00\n"
                   "bob,2026-10-02T07:00:00Z\ncarol,2026-10-02 06:00:00.000000 UTC\n")
    assert read_timestamps(bad) == {"alice": datetime(2026, 10, 2, 8, 0, 0),
                                    "bob": datetime(2026, 10, 2, 7, 0, 0),
                                    "carol": datetime(2026, 10, 2, 6, 0, 0)}


def test_a_dot_named_submission_is_graded_and_a_dot_folder_listed(noted):
    row = noted["rows"]["%2Edotstudent"]                    # grader.ids' escaped id
    assert row["status"] == "graded" and float(row["score"]) == float(row["max_score"]) > 0
    assert "skipped: '.git': the name begins with a dot and it holds no nis_lab/ package" \
        in noted["text"]
    ids_rows = list(csv.DictReader(open(noted["out"] / "ids.csv")))
    assert {(r["submission"], r["status"]) for r in ids_rows} >= {
        (".dotstudent", "ok"), (".git", "skipped")}


def test_roster_grades_dot_entries_holding_the_package(tmp_path):
    import zipfile

    from grader.ids import read_roster
    (tmp_path / ".alice" / "nis_lab").mkdir(parents=True)
    (tmp_path / ".carol" / "work" / "nis_lab").mkdir(parents=True)   # one folder down
    (tmp_path / ".git" / "objects").mkdir(parents=True)
    (tmp_path / ".DS_Store").write_text("junk")
    (tmp_path / "._bob.zip").write_bytes(b"\x00\x05\x16\x07 AppleDouble")  # macOS's
    with zipfile.ZipFile(tmp_path / ".bob.zip", "w") as zf:
        zf.writestr("nis_lab/__init__.py", "")
    with zipfile.ZipFile(tmp_path / ".erin.zip", "w") as zf:
        zf.writestr("notes/readme.txt", "no package")
    (tmp_path / ".link").symlink_to(tmp_path / ".alice")
    roster = read_roster(tmp_path, "nis_lab")
    assert set(roster.entries) == {"%2Ealice", "%2Ebob", "%2Ecarol"}
    assert {s.name for s in roster.skipped} == {".git", ".DS_Store", "._bob.zip",
                                                ".erin.zip", ".link"}
    reasons = {s.name: s.reason for s in roster.skipped}
    assert "symbolic link" in reasons.pop(".link")
    assert all("holds no nis_lab/ package" in r for r in reasons.values())
    # without a lab (an old caller), a dot name is listed as before, never dropped
    assert set(read_roster(tmp_path).entries) == set()
