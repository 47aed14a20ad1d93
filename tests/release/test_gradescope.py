"""The Gradescope autograder, run end to end against a fake /autograder root."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile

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


@needs_bwrap
def test_the_stub_scores_nothing_through_run_autograder(tmp_path, autograder_zip):
    root = _fake_root(tmp_path, autograder_zip, 6, lab("nis_lab").stub_dir)
    subprocess.run(["bash", str(root / "source" / "run_autograder")],
                   env={"PATH": "/usr/bin:/bin", "AUTOGRADER_ROOT": str(root),
                        "AUTOGRADER_PYTHON": sys.executable},
                   capture_output=True, text=True, timeout=300, check=True)
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 < results["max_score"]
