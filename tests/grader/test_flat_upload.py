"""A Gradescope upload of the package's files, not their folder (issue 26 item 11).

Dragging ``__init__.py`` and the modules into Gradescope puts them at the submission's
top level; intake found no ``<lab>/__init__.py`` and the reference scored 0/71.  Now the
top level is taken as the package -- under the same rules as a package folder: nothing
refused inside a package gets in this way, and a ``<lab>/`` folder, two of them, or a
linked ``__init__.py`` are treated as before.
"""

from __future__ import annotations

import os
import shutil
import zipfile

import pytest
from helpers import make_submission

from course.labs import lab as lab_record
from grader.intake import SubmissionError, take_in


def _flat(dest, lab="irls_lab"):
    """The reference's files at ``dest``'s top level (irls_lab: a package of modules)."""
    shutil.copytree(lab_record(lab).package_dir, dest,
                    ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _work(tmp_path, name="work"):
    w = tmp_path / name
    w.mkdir()
    return w


def test_the_packages_files_at_the_top_level_are_the_package(tmp_path):
    sub = _flat(tmp_path / "submission")
    modules = sorted(p.name for p in sub.glob("*.py"))
    assert len(modules) > 1 and "__init__.py" in modules      # a package of several modules
    got = take_in(sub, "irls_lab", _work(tmp_path))
    assert got.flat and got.package_dir.name == "irls_lab"
    assert sorted(got.files) == [f"irls_lab/{m}" for m in modules]
    assert sorted(p.name for p in got.package_dir.glob("*.py")) == modules
    # a zip of the files (no folder in it) is the same
    z = tmp_path / "files.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for m in modules:
            zf.write(sub / m, m)
    got = take_in(z, "irls_lab", _work(tmp_path, "work2"))
    assert got.flat and sorted(got.files) == [f"irls_lab/{m}" for m in modules]


def test_a_flat_upload_smuggles_nothing_a_package_could_not_hold(tmp_path):
    """What intake refuses or ignores inside a package it refuses or ignores at a flat top
    level, and nothing lands outside ``<work>/sub/<lab>/``."""
    sub = _flat(tmp_path / "submission", "nis_lab")
    (sub / "conftest.py").write_text("import os; os.system('echo pwned')\n")
    (sub / "sitecustomize.py").write_text("x = 1\n")
    (sub / "evil.pth").write_text("import os\n")
    (sub / "pytest.ini").write_text("[pytest]\n")
    (sub / "notes.txt").write_text("not code")
    (sub / "my-module.py").write_text("x = 1\n")            # not an identifier
    os.symlink("/etc/passwd", sub / "passwd.py")
    (sub / "__pycache__").mkdir()
    (sub / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"\0")
    work = _work(tmp_path)
    got = take_in(sub, "nis_lab", work)
    assert got.flat
    refused = " ".join(got.refused)
    for name in ("conftest.py", "sitecustomize.py", "evil.pth", "pytest.ini", "passwd.py"):
        assert f"nis_lab/{name}" in refused, name
    assert {"nis_lab/notes.txt", "nis_lab/my-module.py", "nis_lab/__pycache__"} <= set(got.ignored)
    copied = sorted(p.relative_to(work).as_posix() for p in work.rglob("*") if p.is_file())
    assert all(c.startswith("sub/nis_lab/") and c.endswith(".py") for c in copied), copied
    assert not [c for c in copied if c.rsplit("/", 1)[1] in
                {"conftest.py", "sitecustomize.py", "passwd.py"}]
    # nothing of the folder the upload sits in is listed (it is not the student's)
    (tmp_path / "instructor_secret.py").write_text("x = 1\n")
    got = take_in(sub, "nis_lab", _work(tmp_path, "work2"))
    assert not [n for n in got.files + got.ignored + got.refused if "instructor_secret" in n]


def test_a_package_folder_still_wins_and_existing_refusals_stay(tmp_path):
    # a <lab>/ folder beside a top-level __init__.py: the folder is the package, as before
    sub = make_submission(tmp_path / "both")
    (sub / "__init__.py").write_text("raise SystemExit('the top level is not the package')\n")
    got = take_in(sub, "nis_lab", _work(tmp_path))
    assert not got.flat and "nis_lab/__init__.py" in got.files
    assert "__init__.py" in got.ignored          # listed beside the package, never copied
    # two packages: refused, even with a top-level __init__.py to fall back on
    two = tmp_path / "two"
    for d in ("a", "b"):
        make_submission(two / d)
    (two / "__init__.py").write_text("")
    with pytest.raises(SubmissionError, match="more than one"):
        take_in(two, "nis_lab", _work(tmp_path, "w2"))
    # a linked top-level __init__.py: refused
    link = tmp_path / "link"
    link.mkdir()
    os.symlink(lab_record("nis_lab").package_dir / "__init__.py", link / "__init__.py")
    with pytest.raises(SubmissionError, match="symlink"):
        take_in(link, "nis_lab", _work(tmp_path, "w3"))
    # no package and no top-level __init__.py: the message says what to upload
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "nis.py").write_text("x = 1\n")
    with pytest.raises(SubmissionError, match="or all the files inside it: __init__.py"):
        take_in(empty, "nis_lab", _work(tmp_path, "w4"))


def test_the_reference_laid_out_flat_gets_full_marks(tmp_path):
    """A real grade, in the sandbox: irls_lab's reference modules dragged in flat."""
    from helpers import need_sandbox

    from grader.pipeline import Options, grade
    need_sandbox()
    sub = _flat(tmp_path / "submission")
    got = grade("irls_lab", sub, tmp_path / "out", Options(student_id="flat"))
    failed = [(t["name"], t["output"][:120]) for t in got.tests if t["status"] != "passed"]
    assert got.max_score > 0 and got.score == got.max_score, failed


def test_the_student_readme_says_what_to_upload():
    from course.release.bundle import README
    text = " ".join(README.read_text(encoding="utf-8").split())
    assert "select every file inside it" in text
    assert "files at the top level of an upload are taken as the package" in text
