"""The student bundle's labs work on their own, as a student runs them."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from course.labs import LABS
from course.release import bundle


@pytest.fixture(scope="module")
def student(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    (site / "index.html").write_text("<html>the book</html>")
    return bundle.assemble(tmp_path_factory.mktemp("release"), site=site)


def test_the_bundle_is_the_allow_list(student):
    top = sorted(p.name for p in student.iterdir())
    assert top == ["README.md", "labs", "site"]
    assert sorted(p.name for p in (student / "labs").iterdir()) == sorted(x.name for x in LABS)
    assert not list(student.rglob("__pycache__"))


def test_a_missing_site_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="make book"):
        bundle.assemble(tmp_path, site=tmp_path / "nowhere")


@pytest.mark.parametrize("lab", LABS, ids=lambda x: x.name)
def test_a_lab_folder_runs_its_public_checks_alone(student, tmp_path, lab):
    """Copied anywhere, with a solution in place, a lab's checks run and pass: the lab
    folder carries the no-inverse check its rules test imports."""
    work = tmp_path / lab.name
    shutil.copytree(student / "labs" / lab.name, work)
    shutil.rmtree(work / lab.name)
    shutil.copytree(lab.package_dir, work / lab.name,
                    ignore=shutil.ignore_patterns("__pycache__"))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                          cwd=work, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert " passed" in proc.stdout and "skipped" not in proc.stdout
