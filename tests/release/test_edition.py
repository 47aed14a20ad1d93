"""The course edition's sources: no instructor guide, no "clone the repository" (issue 26, 9)."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from course.paths import ROOT
from course.release import edition, leaks


@pytest.fixture
def work(tmp_path):
    """The page sources and toc as the release copies them (the tracked files)."""
    shutil.copy2(ROOT / "_toc.yml", tmp_path / "_toc.yml")
    shutil.copytree(ROOT / "book", tmp_path / "book",
                    ignore=shutil.ignore_patterns("__pycache__", "_build"))
    return tmp_path


def test_the_course_edition_has_no_instructor_guide_and_no_link_to_it(work):
    assert (work / "book" / "instructor_guide.md").exists()      # the check can see it
    assert "instructor_guide" in (work / "_toc.yml").read_text()
    assert edition.prepare(work) == ["book/instructor_guide"]
    assert not (work / "book" / "instructor_guide.md").exists()
    assert "instructor_guide" not in (work / "_toc.yml").read_text()
    # A link left to the removed page would fail the edition's -W -n build; no page has one.
    linking = [p.name for p in work.joinpath("book").rglob("*.md")
               if "instructor_guide" in p.read_text(encoding="utf-8")]
    assert linking == []
    # The toc is still the rest of the book, untouched.
    before = [x for x in re.findall(r"file: (\S+)", (ROOT / "_toc.yml").read_text())
              if x != "book/instructor_guide"]
    assert re.findall(r"file: (\S+)", (work / "_toc.yml").read_text()) == before


def test_the_student_intro_does_not_tell_a_student_to_clone_the_repository(work):
    own = (ROOT / "book" / "intro.md").read_text(encoding="utf-8")
    assert "make venv" in own and "clone of the course repository" in own
    edition.prepare(work)
    intro = (work / "book" / "intro.md").read_text(encoding="utf-8")
    assert "make venv" not in intro and "clone" not in intro
    assert "<!--" not in intro            # every marker resolved, none left half-open
    assert "reads in plain Jupyter with every\nnumber filled in" in intro
    # The self-study edition keeps its wording and shows no course-edition text.
    assert "course-edition: A downloaded notebook" in own


def test_unbalanced_markers_fail_closed():
    with pytest.raises(ValueError, match="unbalanced"):
        edition.edit_page("a <!-- self-study-only --> the secret passage")


def test_a_renamed_instructor_page_stops_the_edition(work):
    toc = work / "_toc.yml"
    toc.write_text(toc.read_text().replace("book/instructor_guide", "book/teachers"))
    with pytest.raises(ValueError, match="instructor_guide"):
        edition.prepare(work)


def test_the_leak_check_refuses_an_instructor_guide_in_a_bundle(tmp_path):
    """The second line of defence: a bundle holding the guide's page or source is a leak."""
    (tmp_path / "site" / "book").mkdir(parents=True)
    (tmp_path / "site" / "index.html").write_text("<html>the book</html>")
    assert leaks.check(tmp_path, ROOT) == []
    (tmp_path / "site" / "book" / "instructor_guide.html").write_text("<html>rules</html>")
    (tmp_path / "site" / "_sources" / "book").mkdir(parents=True)
    (tmp_path / "site" / "_sources" / "book" / "instructor_guide.md").write_text("rules")
    found = sorted((x.kind, x.where) for x in leaks.check(tmp_path, ROOT))
    assert found == [("instructor-side file", "site/_sources/book/instructor_guide.md"),
                     ("instructor-side file", "site/book/instructor_guide.html")]


def test_a_failed_leak_check_removes_the_leaking_folder(tmp_path, capsys):
    """Issue 26 item 6: no zip, and no leaking ``student/`` folder left to hand out."""
    from course.release import __main__ as cli
    from course.release import bundle

    site = tmp_path / "site"
    (site / "book").mkdir(parents=True)
    (site / "index.html").write_text("<html>the book</html>")
    (site / "book" / "instructor_guide.html").write_text("<html>rules</html>")
    out = tmp_path / "release"
    made = bundle.build(out, site=site)
    assert [x.where for x in made.leaks] == ["site/book/instructor_guide.html"]
    assert made.zip is None and not (out / "student.zip").exists()
    assert made.folder == out / "student" and not made.folder.exists()
    # The command says so and fails.
    monkey = pytest.MonkeyPatch()
    monkey.setattr(bundle, "RELEASE", out)
    monkey.setattr(bundle.build, "__defaults__", (out, bundle.HTML, ROOT))
    try:
        assert cli.main(["student", "--site", str(site)]) == 1
    finally:
        monkey.undo()
    said = capsys.readouterr().out
    assert "no zip written" in said and "removed" in said and not made.folder.exists()
    # A clean site still gives the folder and the zip.
    (site / "book" / "instructor_guide.html").unlink()
    made = bundle.build(out, site=site)
    assert made.leaks == () and made.folder.is_dir() and made.zip.exists()


def test_no_student_page_says_from_the_repository_root(work):
    """Issue 26 item 10: a student holding the bundle has no repository root."""
    assert "From the repository root" in (work / "book" / "labs" / "nis_lab.md").read_text()
    edition.prepare(work)
    saying = [p.name for p in work.joinpath("book").rglob("*.md")
              if re.search(r"(?i)from the repository root", p.read_text(encoding="utf-8"))]
    assert saying == []
    assert "From the top folder of your bundle (the one holding `labs/`):" in (
        work / "book" / "labs" / "nis_lab.md").read_text()


def test_make_release_builds_the_book_from_the_prepared_sources(tmp_path, monkeypatch):
    """The wiring: the course edition's build (stood in for here; the real one takes
    minutes) sees a tree without the guide and with the student intro."""
    from course.release import bundle

    seen = {}

    def fake_build(cmd, cwd, env):
        work = cwd
        seen["guide"] = (work / "book" / "instructor_guide.md").exists()
        seen["toc"] = "instructor_guide" in (work / "_toc.yml").read_text()
        seen["intro"] = (work / "book" / "intro.md").read_text(encoding="utf-8")
        seen["edition"] = env["COURSE_EDITION"]
        (work / "_build" / "html").mkdir(parents=True)
        return subprocess.CompletedProcess(cmd, 0)

    monkeypatch.setattr(bundle.subprocess, "run", _passthrough(fake_build))
    site = bundle.build_edition_site(tmp_path / "edition", ROOT)
    assert site == tmp_path / "edition" / "_build" / "html"
    assert seen["edition"] == "student" and not seen["guide"] and not seen["toc"]
    assert "make venv" not in seen["intro"] and "instructor_guide" not in seen["intro"]
    assert (ROOT / "book" / "instructor_guide.md").exists()     # the instructor's tree untouched


def _passthrough(fake):
    """``subprocess.run`` for git (copy_tracked lists the tracked files), ``fake`` for the
    book build."""
    real = subprocess.run

    def run(cmd, *args, **kw):
        if cmd[0] == "git":
            return real(cmd, *args, **kw)
        return fake(cmd, kw["cwd"], kw["env"])
    return run
