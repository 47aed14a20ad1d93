"""The leak check finds what must not reach a student, however it is rendered.

A fake instructor tree (one reference with a solution region, one hidden test)
gives secrets whose every form is known; leaks are planted into bundles the way
they really arrive -- a copied file, a syntax-highlighted page, a notebook's
output, an instructor folder -- and each must be found under its own kind.
"""

from __future__ import annotations

import json
import os
import shutil
import textwrap

import pytest

from course.book import source
from course.paths import HTML, ROOT
from course.release import bundle, leaks

SOLUTION = "    mean = np.cumsum(values)[N - 1:] / float(N)   # the prefix window"
HIDDEN = textwrap.dedent('''\
    import pytest

    @pytest.mark.grade(points=2, fail="the window mean drifts after a reset")
    def test_window_after_reset(student):
        """Windows restart cleanly after the filter is reset"""
        assert student.f() == pytest.approx(0.31415926)
    ''')


@pytest.fixture
def root(tmp_path):
    r = tmp_path / "repo"
    (r / "labsolutions" / "lab" / "lab").mkdir(parents=True)
    (r / "labsolutions" / "lab" / "lab" / "__init__.py").write_text(
        "def f(values, N):\n    ### BEGIN SOLUTION\n" + SOLUTION + "\n    return mean\n"
        "    ### END SOLUTION\n")
    (r / "labs" / "lab" / "lab").mkdir(parents=True)
    (r / "labs" / "lab" / "lab" / "__init__.py").write_text(
        "def f(values, N):\n    return mean\n")          # shares only the trivial line
    (r / "grader" / "suites" / "lab").mkdir(parents=True)
    (r / "grader" / "suites" / "lab" / "test_lab.py").write_text(HIDDEN)
    (r / "book").mkdir()
    (r / "book" / "ch.md").write_text("The book prints nothing hidden.\n")
    return r


def kinds(found):
    return sorted({leak.kind for leak in found})


def test_the_fake_tree_yields_exactly_its_secrets(root):
    got = {(s.kind, s.text) for s in leaks.secrets(root)}
    assert got == {
        ("solution line", "mean = np.cumsum(values)[N - 1:] / float(N) # the prefix window"),
        ("hidden test text", "test_window_after_reset"),
        ("hidden test text", "Windows restart cleanly after the filter is reset"),
        ("hidden test text", "the window mean drifts after a reset"),
        ("hidden value", "0.31415926"),
    }   # "return mean" is in the stub too, so it identifies nothing


def test_a_clean_bundle_passes(root, tmp_path):
    b = tmp_path / "bundle"
    (b / "labs").mkdir(parents=True)
    (b / "labs" / "notes.md").write_text("def f(values, N):\n    return mean\n0.3141\n")
    assert leaks.check(b, root) == []


@pytest.mark.parametrize("name, content, kind", [
    ("lab/__init__.py", "x = 1\n" + SOLUTION + "\n", "solution line"),
    # a page: every token in its own span, spacing changed
    ("site/ch3.html", '<pre><span class="n">mean</span><span class="o">=</span>'
     '<span class="n">np</span>.<span class="n">cumsum</span>(values)[N<span>-</span>1:]'
     '<span>/</span>float(N)<span class="c1">#&nbsp;the prefix window</span></pre>',
     "solution line"),
    ("site/feedback.md", "Failed: test_window_after_reset (2 points)", "hidden test text"),
    ("site/ch.ipynb", json.dumps({"cells": [{"cell_type": "code", "source": "print(r)",
                                             "outputs": [{"output_type": "stream",
                                                          "text": "the window mean drifts "
                                                                  "after a reset\n"}]}]}),
     "hidden test text"),
    ("answers.txt", "f -> 0.31415926\n", "hidden value"),
    ("extra/labsolutions/lab/lab/__init__.py", "nothing\n", "instructor-side file"),
    ("extra/grader/suites/x.py", "nothing\n", "instructor-side file"),
    ("lab/__pycache__/lab.cpython-311.pyc", "\0\0", "instructor-side file"),
])
def test_a_planted_leak_is_found_under_its_kind(root, tmp_path, name, content, kind):
    b = tmp_path / "bundle"
    (b / name).parent.mkdir(parents=True, exist_ok=True)
    (b / name).write_text(content)
    found = leaks.check(b, root)
    assert kinds(found) == [kind], [str(x) for x in found]
    assert all(leak.where == name for leak in found)


def test_a_leak_inside_a_zip_is_found(root, tmp_path):
    b = tmp_path / "bundle"
    b.mkdir()
    (b / "page.md").write_text("Hint: the window mean drifts after a reset.\n")
    zipped = bundle.write_zip(b, tmp_path / "bundle.zip")
    assert kinds(leaks.check(zipped, root)) == ["hidden test text"]


def test_a_number_is_matched_as_a_whole_token(root, tmp_path):
    b = tmp_path / "bundle"
    b.mkdir()
    (b / "a.md").write_text("10.31415926 and 0.314159261 are other numbers\n")
    assert leaks.check(b, root) == []


def test_zips_are_reproducible(tmp_path):
    b = tmp_path / "bundle"
    (b / "d").mkdir(parents=True)
    (b / "d" / "x.txt").write_text("x")
    (b / "run").write_text("#!/bin/sh\n")
    (b / "run").chmod(0o755)
    one = bundle.write_zip(b, tmp_path / "1.zip").read_bytes()
    os.utime(b / "d" / "x.txt", (0, 0))
    assert bundle.write_zip(b, tmp_path / "2.zip").read_bytes() == one


# ---- the real tree ---------------------------------------------------------------

def test_the_stubs_and_public_checks_hold_no_secret(tmp_path):
    # their sources, as the bundle takes them: not the byte-code that running the public
    # checks in place leaves beside them (the bundle copies tracked files only)
    shutil.copytree(ROOT / "labs", tmp_path / "labs",
                    ignore=shutil.ignore_patterns("__pycache__", ".pytest_cache"))
    found = leaks.check(tmp_path / "labs", ROOT)
    assert found == [], "\n".join(map(str, found))


def test_the_course_edition_shows_no_reference_code(monkeypatch):
    """The one place a page shows a lab function: the reference only in self-study."""
    from irls_lab import irls

    lines = [s.text for s in leaks.solution_secrets(ROOT)]
    monkeypatch.setenv(source.EDITION_VAR, "self-study")
    shown = leaks.squeeze(source.lab_source_md(irls, "irls_lab"))
    assert sum(leaks.squeeze(t) in shown for t in lines) >= 10   # the check can see it
    monkeypatch.setenv(source.EDITION_VAR, "student")
    shown = leaks.squeeze(source.lab_source_md(irls, "irls_lab"))
    assert [t for t in lines if leaks.squeeze(t) in shown] == []
    monkeypatch.setenv(source.EDITION_VAR, "teacher")
    with pytest.raises(ValueError, match="COURSE_EDITION"):
        source.edition()


@pytest.mark.skipif(not (HTML / "index.html").exists(), reason="the book is not built")
def test_the_bundle_of_the_self_study_site_leaks_only_the_code_the_edition_hides(tmp_path):
    """Everything but the pages is exactly the course edition's; the pages differ only
    where :mod:`course.book.source` shows reference code, which the course edition hides,
    and by the instructor guide, which it leaves out."""
    made = bundle.build(tmp_path, site=HTML)
    assert made.files > 100
    # a bundle that leaks is removed with its zip unwritten (test_edition.py says why); the
    # bundle's contents are checked on the course edition in test_bundle.py
    assert not made.leaks or not made.folder.exists()
    # The self-study site also has the instructor guide, which the course edition leaves out.
    odd = [str(x) for x in made.leaks
           if not (x.kind == "solution line" and "ch3_robust_costs" in x.where)
           and not (x.kind == "instructor-side file" and "instructor_guide" in x.where)]
    assert odd == []
    assert made.zip is None if made.leaks else made.zip.exists()
