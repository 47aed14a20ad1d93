"""``make autograder`` refuses to pack without an untracked file (issue 26 item 3)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile

import pytest

from course.paths import ROOT
from course.release import gradescope


def _git(repo, *args):
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True,
                   env={"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "PATH": "/usr/bin:/bin",
                        "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t", "HOME": str(repo)})


@pytest.fixture
def repo(tmp_path):
    """A small course tree under git: the lock, one tracked suite file, a .gitignore."""
    r = tmp_path / "course"
    (r / "grader" / "suites" / "nis_lab").mkdir(parents=True)
    shutil.copy2(ROOT / "requirements.lock", r / "requirements.lock")
    (r / "grader" / "suites" / "nis_lab" / "test_old.py").write_text("def test_old(): pass\n")
    (r / ".gitignore").write_text("scratch/\n")
    _git(r, "init", "-q")
    _git(r, "add", ".")
    _git(r, "commit", "-qm", "start")
    return r


def test_an_untracked_new_test_stops_the_zip_and_is_named(repo, tmp_path, capsys):
    new = repo / "grader" / "suites" / "nis_lab" / "test_new.py"
    new.write_text("def test_new(): pass\n")
    (repo / "scratch").mkdir()
    (repo / "scratch" / "notes.txt").write_text("ignored: never named, never packed")
    (repo / "book").mkdir()
    (repo / "book" / "draft.md").write_text("a page: the grading image leaves book/ out")
    out = tmp_path / "out"
    with pytest.raises(gradescope.UntrackedFiles) as err:
        gradescope.build("nis_lab", out=out, root=repo)
    assert err.value.paths == ["grader/suites/nis_lab/test_new.py"]
    assert "grader/suites/nis_lab/test_new.py" in str(err.value) and "git add" in str(err.value)
    assert not (out / "autograder-nis_lab.zip").exists()

    # Once added (staged is enough: the index is what is packed), the zip has it.
    _git(repo, "add", str(new))
    made = gradescope.build("nis_lab", out=out, root=repo)
    names = zipfile.ZipFile(made).namelist()
    assert "grader/suites/nis_lab/test_new.py" in names
    assert not [n for n in names if n.startswith(("scratch/", "book/"))]


def test_the_command_fails_with_the_message(monkeypatch, capsys, repo):
    (repo / "grader" / "new_helper.py").write_text("X = 1\n")
    monkeypatch.setattr(gradescope, "ROOT", repo)
    monkeypatch.setattr(gradescope.build, "__defaults__", (gradescope.RELEASE, repo))
    assert gradescope.main(["build", "--lab", "nis_lab"]) == 2
    said = capsys.readouterr().err
    assert "grader/new_helper.py" in said and "not tracked by git" in said
