"""The Gradescope autograder, run end to end against a fake /autograder root."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from course.labs import lab
from course.release import gradescope

needs_bwrap = pytest.mark.skipif(shutil.which("bwrap") is None,
                                 reason="bubblewrap (bwrap) is not installed")


@pytest.fixture(scope="module")
def autograder_zip(tmp_path_factory):
    return gradescope.build("nis_lab", out=tmp_path_factory.mktemp("release"))


def test_the_zip_has_gradescopes_layout(autograder_zip):
    with zipfile.ZipFile(autograder_zip) as z:
        names = set(z.namelist())
        modes = {i.filename: i.external_attr >> 16 for i in z.infolist()}
        run = z.read("run_autograder").decode()
    assert {"setup.sh", "run_autograder", "requirements.lock", "pyproject.toml",
            "Makefile", "grader/__main__.py"} <= names
    assert modes["run_autograder"] & 0o111 and modes["setup.sh"] & 0o111
    assert "--lab nis_lab" in run and "AUTOGRADER_ROOT" in run
    assert not any(n.startswith(("book/", "tests/")) for n in names)


def test_an_unknown_lab_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown lab 'kf_lab'"):
        gradescope.build("kf_lab", out=tmp_path)


@pytest.mark.parametrize("meta, sid", [
    ({"id": 3, "users": [{"id": 812, "email": "x@y"}]}, "812"),
    ({"id": 3, "users": [{"id": 9}, {"id": 40}]}, "40+9"),     # sorted as text: one seed a group
    ({"id": 3, "users": []}, "submission-3"),
])
def test_the_seed_id_comes_from_the_metadata(tmp_path, meta, sid):
    p = tmp_path / "submission_metadata.json"
    p.write_text(json.dumps(meta))
    assert gradescope.student_id(p) == sid


def test_missing_metadata_is_a_clear_error(tmp_path):
    with pytest.raises(SystemExit, match="no submission metadata"):
        gradescope.student_id(tmp_path / "absent.json")


def _fake_root(tmp_path, autograder_zip, user_id, package):
    root = tmp_path / f"autograder-{user_id}"
    (root / "results").mkdir(parents=True)
    with zipfile.ZipFile(autograder_zip) as z:
        z.extractall(root / "source")
    (root / "source" / "run_autograder").chmod(0o755)
    shutil.copytree(package, root / "submission" / "nis_lab")
    (root / "submission_metadata.json").write_text(
        json.dumps({"id": 77, "users": [{"id": user_id, "email": "s@uni.edu"}]}))
    return root


@needs_bwrap
def test_run_autograder_grades_a_submission_into_results_json(tmp_path, autograder_zip):
    """The reference scores full marks, seeded by the user's id (not "submission")."""
    root = _fake_root(tmp_path, autograder_zip, 5150, lab("nis_lab").package_dir)
    proc = subprocess.run(["bash", str(root / "source" / "run_autograder")],
                          env={"PATH": "/usr/bin:/bin", "AUTOGRADER_ROOT": str(root),
                               "AUTOGRADER_PYTHON": sys.executable},
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == results["max_score"] > 0
    assert results["extra_data"]["student_id"] == "5150"
    assert "grader_failed" not in results["extra_data"]
    # grader.log is kept where Gradescope keeps anything: run_autograder's (hidden) output
    assert "# grader log (instructor only)" in proc.stdout
    assert results["stdout_visibility"] == "hidden"
    hidden = [t for t in results["tests"] if "hidden" in t["tags"]]
    assert hidden and all(t["visibility"] != "visible" for t in hidden)


@needs_bwrap
def test_the_stub_scores_nothing_through_run_autograder(tmp_path, autograder_zip):
    root = _fake_root(tmp_path, autograder_zip, 6, lab("nis_lab").stub_dir)
    subprocess.run(["bash", str(root / "source" / "run_autograder")],
                   env={"PATH": "/usr/bin:/bin", "AUTOGRADER_ROOT": str(root),
                        "AUTOGRADER_PYTHON": sys.executable},
                   capture_output=True, text=True, timeout=300, check=True)
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 < results["max_score"]


def _run(root, python=sys.executable, path="/usr/bin:/bin"):
    return subprocess.run(["bash", str(root / "source" / "run_autograder")],
                          env={"PATH": path, "AUTOGRADER_ROOT": str(root),
                               "AUTOGRADER_PYTHON": python},
                          capture_output=True, text=True, timeout=300)


def _assert_failed_neutrally(results):
    """Score 0, the neutral sentence for the student (no traceback, no 'sandbox',
    no 'install'); Gradescope's stdout (the reason) stays instructors-only."""
    assert results["score"] == 0
    assert results["output"] == gradescope.FAILED_MESSAGE
    assert results["stdout_visibility"] == "hidden"
    assert results["extra_data"]["grader_failed"] is True
    for word in ("Traceback", "sandbox", "bubblewrap", "Install", "Error"):
        assert word not in results["output"]


def test_the_failure_message_fits_the_shells_last_resort():
    # the trap writes it inside a single-quoted JSON string
    assert not set("'\"\\") & set(gradescope.FAILED_MESSAGE)


@needs_bwrap
def test_a_broken_suite_still_writes_results_json(tmp_path, autograder_zip):
    """The grader itself fails (a hidden suite file that does not compile: pytest cannot
    collect, the grader exits 2): results.json is still there, every test at 0, and the
    reason is in run_autograder's output (Gradescope's hidden stdout), grader.log too."""
    root = _fake_root(tmp_path, autograder_zip, 31, lab("nis_lab").package_dir)
    (root / "source" / "grader" / "suites" / "nis_lab" / "test_zz_broken.py").write_text(
        "def test_x(:\n")
    proc = _run(root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0
    assert results["extra_data"]["reason"].startswith("the grader exited with status 2")
    assert "grading failed" in proc.stdout and "# grader log (instructor only)" in proc.stdout
    assert "grader error:" in proc.stdout
    assert all(t["score"] == 0 for t in results["tests"])


def test_no_metadata_still_writes_results_json(tmp_path, autograder_zip):
    root = _fake_root(tmp_path, autograder_zip, 32, lab("nis_lab").package_dir)
    (root / "submission_metadata.json").unlink()
    proc = _run(root)
    assert proc.returncode == 0
    results = json.loads((root / "results" / "results.json").read_text())
    _assert_failed_neutrally(results)
    assert "no submission metadata" in results["extra_data"]["reason"]
    assert "no submission metadata" in proc.stdout


def test_no_python_still_writes_results_json(tmp_path, autograder_zip):
    """Not even the venv's Python starts (setup.sh failed): the shell's trap writes it."""
    root = _fake_root(tmp_path, autograder_zip, 33, lab("nis_lab").package_dir)
    (root / "results" / "results.json").write_text('{"score": 99, "tests": []}')  # stale
    proc = _run(root, python=str(tmp_path / "no-such-python"))
    assert proc.returncode == 0
    results = json.loads((root / "results" / "results.json").read_text())
    _assert_failed_neutrally(results)
    assert "wrote a score of 0" in proc.stdout


def test_hidden_tests_never_go_out_visible():
    """A hidden test left 'visible' by its marker is given after_due_date, so the total
    (which Gradescope withholds while a test is hidden) and the test wait alike."""
    res = {"score": 3.0, "visibility": "visible", "tests": [
        {"name": "p", "tags": ["public"], "visibility": "visible", "score": 1.0},
        {"name": "h", "tags": ["hidden"], "visibility": "visible", "score": 2.0},
        {"name": "h2", "tags": ["hidden"], "visibility": "after_published", "score": 0.0}]}
    out = gradescope.hide_total(res)
    assert [t["visibility"] for t in out["tests"]] == ["visible", "after_due_date",
                                                         "after_published"]
    assert out["stdout_visibility"] == "hidden"


def test_the_grading_image_gets_only_what_grading_needs(autograder_zip):
    """requirements-grader.lock: the lock's own pins and hashes for NumPy, SciPy, pytest
    (and what the lock says each pulls in), the editable install's setuptools and wheel,
    and uv; none of the book's toolchain."""
    with zipfile.ZipFile(autograder_zip) as z:
        sub = z.read("requirements-grader.lock").decode()
        setup = z.read("setup.sh").decode()
    lock = (gradescope.ROOT / "requirements.lock").read_text()
    names = {ln.split("==")[0] for ln in sub.splitlines() if "==" in ln and ln[0].isalnum()}
    assert names == {"numpy", "scipy", "pytest", "iniconfig", "packaging", "pluggy",
                     "pygments", "setuptools", "wheel", "uv"}
    for line in sub.splitlines():                   # every pin and hash as the lock has it
        if line.strip() and not line.startswith("#"):
            assert line in lock.splitlines(), line
    assert "jupyter-book" not in sub and "sphinx" not in sub and "matplotlib" not in sub
    assert "requirements-grader.lock" in setup and "selftest --lab nis_lab" in setup
    assert "make venv" not in setup


def test_a_package_missing_from_the_lock_is_refused():
    with pytest.raises(ValueError, match="not in the lock: nosuchpkg"):
        gradescope.grader_requirements("numpy==1.0 \\\n    --hash=sha256:00\n",
                                       ("numpy", "nosuchpkg"))


SETUP_JOB_SECONDS = 900


@needs_bwrap
def test_setup_sh_builds_a_warm_grading_environment(tmp_path, autograder_zip):
    """setup.sh in a throw-away /autograder (as far as this machine allows: apt-get is
    skipped, SETUP_NO_APT, since this Debian machine has bubblewrap and its Python;
    the interpreter is this project's 3.11).  It makes a venv from the grader subset
    (from PyPI), installs the package, byte-compiles, probes the sandbox and runs
    selftest; then run_autograder grades with that venv alone."""
    root = _fake_root(tmp_path, autograder_zip, 71, lab("nis_lab").package_dir)
    base = Path(sys.base_prefix) / "bin" / f"python{sys.version_info[0]}.{sys.version_info[1]}"
    proc = subprocess.run(["bash", str(root / "source" / "setup.sh")],
                          # the machine's environment (its certificates and package
                          # index settings reach PyPI), the venv's PATH left out
                          env={**os.environ, "PATH": "/usr/bin:/bin",
                               "AUTOGRADER_SOURCE": str(root / "source"),
                               "SETUP_NO_APT": "1", "SETUP_PYTHON": str(base)},
                          capture_output=True, text=True, timeout=SETUP_JOB_SECONDS)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr[-3000:])
    assert "sandbox mode: bubblewrap" in proc.stdout
    assert "setup.sh: grading with" in proc.stdout
    venv = root / "source" / ".venv" / "bin" / "python"
    listed = subprocess.run([str(venv), "-m", "pip", "list", "--format=freeze"],
                            capture_output=True, text=True, check=True).stdout
    assert "numpy==" in listed and "scipy==" in listed and "pytest==" in listed
    assert "Sphinx" not in listed and "jupyter-book" not in listed
    proc = _run(root, python=str(venv))
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == results["max_score"] > 0, proc.stdout[-2000:]
