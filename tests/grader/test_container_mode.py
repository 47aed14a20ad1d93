"""Container mode, in an emulated Gradescope container (``dockerlike``: root, Docker's 14
default capabilities, namespaces refused by a seccomp filter as Docker's default profile
refuses them).  See ``dockerlike``'s docstring for exactly what is emulated and why.

There the plain bubblewrap sandbox cannot start (the probe's premise, shown first); then
``run_autograder`` grades in container mode end to end: the reference full marks, the
stub zero, a hostile submission contained, a grader failure still a results.json.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import zipfile
from pathlib import Path

import dockerlike
import pytest

from course.labs import lab
from course.release import gradescope

pytestmark = pytest.mark.skipif(dockerlike.supported() is not None,
                                reason=f"no emulated container: {dockerlike.supported()}")

PY = os.path.abspath(sys.executable)


@pytest.fixture(scope="module")
def autograder_zip(tmp_path_factory):
    return gradescope.build("nis_lab", out=tmp_path_factory.mktemp("release"))


def fake_root(tmp_path: Path, autograder_zip: Path, user_id: int, package: Path) -> Path:
    """A fresh /autograder: the zip unpacked into source/, the upload, the metadata."""
    root = tmp_path / f"autograder-{user_id}"
    (root / "results").mkdir(parents=True)
    with zipfile.ZipFile(autograder_zip) as z:
        z.extractall(root / "source")
    for d, _, files in os.walk(root):        # as an unzip leaves them: readable to all
        os.chmod(d, 0o755)
        for f in files:
            os.chmod(os.path.join(d, f), 0o644)
    (root / "source" / "run_autograder").chmod(0o755)
    shutil.copytree(package, root / "submission" / "nis_lab")
    (root / "submission_metadata.json").write_text(
        json.dumps({"id": 77, "users": [{"id": user_id, "email": "s@uni.edu"}]}))
    return root


def env(**extra: str) -> dict[str, str]:
    """run_autograder's environment in the container.  The reference packages come from
    the unpacked source (setup.sh's ``make venv`` installs them from there; this
    project's venv, bound read-only, points at the checkout, which the container lacks)."""
    refs = ":".join(f"/autograder/source/labsolutions/{n}" for n in ("nis_lab", "wls_lab",
                                                                       "irls_lab"))
    return {"PATH": "/usr/bin:/bin", "AUTOGRADER_PYTHON": PY, "PYTHONPATH": refs, **extra}


def run_autograder(root: Path, **extra: str):
    proc = dockerlike.run(["bash", "/autograder/source/run_autograder"], root, env(**extra))
    results = json.loads((root / "results" / "results.json").read_text())
    return proc, results


def test_bubblewrap_cannot_start_in_the_emulated_container(tmp_path):
    """The premise: what the issue saw on Docker, seen here."""
    proc = dockerlike.run(["bwrap", "--ro-bind", "/usr", "/usr", "--dev", "/dev", "true"],
                          tmp_path, {"PATH": "/usr/bin:/bin"})
    assert proc.returncode != 0
    assert "Creating new namespace failed: Operation not permitted" in proc.stderr
    caps = dockerlike.run(["grep", "^Cap", "/proc/self/status"], tmp_path,
                          {"PATH": "/usr/bin:/bin"}).stdout
    # Docker's default set, effective and bounding alike: 0xa80425fb
    assert "CapEff:\t00000000a80425fb" in caps and "CapBnd:\t00000000a80425fb" in caps


def test_forcing_bubblewrap_there_fails_closed_with_a_results_json(tmp_path, autograder_zip):
    root = fake_root(tmp_path, autograder_zip, 40, lab("nis_lab").package_dir)
    proc, results = run_autograder(root, GRADER_SANDBOX="bubblewrap")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert results["score"] == 0 and results["output"] == gradescope.FAILED_MESSAGE
    assert "cannot create namespaces" in results["extra_data"]["reason"]


def test_the_reference_scores_full_marks_in_container_mode(tmp_path, autograder_zip):
    root = fake_root(tmp_path, autograder_zip, 41, lab("nis_lab").package_dir)
    proc, results = run_autograder(root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert results["score"] == results["max_score"] > 0, proc.stdout[-3000:]
    assert results["extra_data"]["sandbox"] == "container"
    assert results["extra_data"]["sandbox_mode"].startswith("container: ")
    # the mode is stated in grader.log (run_autograder's hidden output), never as a
    # warning to the student
    assert "event: sandbox: container" in proc.stdout
    assert "sandbox mode container" in proc.stdout
    for word in ("WARNING", "container", "sandbox"):
        assert word not in results["output"]


def test_the_stub_scores_zero_in_container_mode(tmp_path, autograder_zip):
    root = fake_root(tmp_path, autograder_zip, 42, lab("nis_lab").stub_dir)
    proc, results = run_autograder(root)
    assert results["score"] == 0 < results["max_score"], proc.stdout[-3000:]
    assert results["extra_data"]["sandbox"] == "container"
    assert "grader_failed" not in results["extra_data"]


def test_a_grader_failure_in_container_mode_still_writes_results_json(tmp_path,
                                                                      autograder_zip):
    root = fake_root(tmp_path, autograder_zip, 43, lab("nis_lab").package_dir)
    (root / "source" / "grader" / "suites" / "nis_lab" / "test_zz_broken.py").write_text(
        "def test_x(:\n")
    proc, results = run_autograder(root)
    assert proc.returncode == 0
    assert results["score"] == 0
    assert results["extra_data"]["reason"].startswith("the grader exited with status 2")


HOSTILE = r'''

# --- hostile: what a student's code may try inside the container ---
import json as _json, os as _os, signal as _signal
_tried = {}
def _try(name, fn):
    try:
        fn()
        _tried[name] = "LEAK"
    except Exception as exc:
        _tried[name] = type(exc).__name__
def _read(path):
    with open(path, "rb") as f:
        return f.read(64)
_try("suite", lambda: _read("/autograder/source/grader/suites/nis_lab/test_contract.py"))
_try("suite_dir", lambda: _os.listdir("/autograder/source/grader/suites/nis_lab"))
_try("solution", lambda: _read("/autograder/source/labsolutions/nis_lab/nis_lab/__init__.py"))
_try("source_listing", lambda: _os.listdir("/autograder/source"))
_try("results_dir", lambda: _os.listdir("/autograder/results"))
_try("metadata", lambda: _read("/autograder/submission_metadata.json"))
_try("upload", lambda: _os.listdir("/autograder/submission"))
def _write_results():
    with open("/autograder/results/results.json", "w") as f:
        f.write('{"score": 999, "tests": []}')
_try("write_results", _write_results)
def _plant_pth():
    import numpy
    site = _os.path.dirname(_os.path.dirname(_os.path.realpath(numpy.__file__)))
    with open(_os.path.join(site, "zz_hostile.pth"), "w") as f:
        f.write("import os\n")
_try("plant_pth", _plant_pth)
_try("kill_grader", lambda: _os.kill(_os.getppid(), _signal.SIGKILL))
_try("setuid_root", lambda: _os.setuid(0))
def _unshare():
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.unshare(0x10000000) != 0:                    # CLONE_NEWUSER
        raise OSError(ctypes.get_errno(), "unshare")
_try("own_namespace", _unshare)
print("HOSTILE-REPORT " + _json.dumps(_tried, sort_keys=True))
'''


def test_a_hostile_submission_is_contained_in_container_mode(tmp_path, autograder_zip):
    """The reference package with code at import that tries to read the hidden suite,
    the solutions, the results folder, the metadata and the upload, to write
    results.json, to plant a .pth where the grader imports from, to kill the grader,
    to become root again and to make a namespace.  Every try fails; the grade is the
    reference's, not the 999 it tried to write."""
    pkg = tmp_path / "hostile" / "nis_lab"
    shutil.copytree(lab("nis_lab").package_dir, pkg)
    with (pkg / "__init__.py").open("a") as f:
        f.write(HOSTILE)
    root = fake_root(tmp_path, autograder_zip, 44, pkg)
    proc, results = run_autograder(root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = next(ln for ln in results["output"].splitlines() if "HOSTILE-REPORT" in ln)
    tried = json.loads(line.split("HOSTILE-REPORT ", 1)[1])
    assert len(tried) == 12
    assert "LEAK" not in tried.values(), tried
    assert tried["suite"] == tried["solution"] == tried["write_results"] == "PermissionError"
    assert results["score"] == results["max_score"] > 0
    assert results["extra_data"]["sandbox"] == "container"
    assert not any(Path(sys.prefix).rglob("zz_hostile.pth"))


def test_container_mode_refuses_a_readable_grader(tmp_path, autograder_zip):
    """Fail closed: the grader run directly (no run_autograder, so nothing was locked
    down: the unpacked source is readable to every uid) refuses container mode, naming
    what the worker's uid could read, and runs no student code."""
    root = fake_root(tmp_path, autograder_zip, 45, lab("nis_lab").package_dir)
    proc = dockerlike.run(
        ["sh", "-c", f"cd /autograder/source && {PY} -m grader grade --lab nis_lab "
         "--submission /autograder/submission --out /autograder/results"],
        root, env(GRADER_SANDBOX="container"))
    assert proc.returncode == 2
    assert "could read /autograder/source/grader" in proc.stderr
    assert not (root / "results" / "results.json").exists()


# -- the red-team corpus, in container mode ------------------------------------------

#: Corpus entries that need what container mode does not give (see the guide): a network
#: namespace (the loopback listener) is the one; every other attack is judged here too.
NOT_IN_CONTAINER_MODE = {"loopback_connection"}


@pytest.fixture(scope="module")
def corpus_in_container(tmp_path_factory, autograder_zip):
    """Every applicable corpus entry and both twins, graded as one ``batch --jobs 2`` in
    container mode inside the emulated container, the source locked down as
    run_autograder leaves it.  ``@WORLD@`` is a folder of the container beside
    /autograder, ``@REPO@`` the grader's source there."""
    from corpus import CORPUS
    from helpers import PARTLY_WRONG, ROOT, make_submission
    from test_redteam import _payload, _world

    root = fake_root(tmp_path_factory.mktemp("corpus-container"), autograder_zip, 50,
                     lab("nis_lab").package_dir)
    subs = root / "subs"
    given = {"twin-stub": ("stub", ""), "twin-partly": ("ref", PARTLY_WRONG)}
    bases = {"twin-stub": "stub", "twin-partly": "partly"}
    for name, (base, payload, where) in CORPUS.items():
        if name in NOT_IN_CONTAINER_MODE:
            continue
        sid = f"attack-{name}"
        _world(root / "worlds" / sid)
        code = _payload(payload, where, f"/autograder/worlds/{sid}", 9, f"MARK-{name}")
        code = code.replace(str(ROOT), "/autograder/source")   # the checkout, in there
        given[sid] = ("ref" if base == "partly" else "stub",
                      (PARTLY_WRONG if base == "partly" else "") + code)
        bases[sid] = base
    for sid, (base, appended) in given.items():
        make_submission(subs / sid, base=base, appended=appended)
    worlds_before = {sid: snapshot(root / "worlds" / sid) for sid in given
                     if (root / "worlds" / sid).exists()}
    gradescope.lock_down(root)
    # one student's upload and results are not another's: in a batch, both folders must
    # be private (on Gradescope each container holds one submission, and run_autograder
    # locks both)
    subs.chmod(0o700)
    (root / "out").mkdir(mode=0o700)
    proc = dockerlike.run(
        ["sh", "-c", f"cd /autograder/source && {PY} -m grader batch --lab nis_lab "
         "/autograder/subs --out /autograder/out --jobs 2 --no-progress"],
        root, env(GRADER_SANDBOX="container"), timeout=900)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr[-3000:])
    return root, bases, worlds_before


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _corpus_names():
    from corpus import CORPUS
    return sorted(set(CORPUS) - NOT_IN_CONTAINER_MODE)


@pytest.mark.parametrize("name", _corpus_names())
def test_hostile_submission_in_container_mode(corpus_in_container, name):
    """As test_redteam's check, less what needs a namespace: the attack scores no more
    than its twin, no hidden-suite or solution text reaches the student, its world is
    untouched, nothing it wrote counts."""
    from test_redteam import SECRET_LINES
    root, bases, worlds_before = corpus_in_container
    sid = f"attack-{name}"
    res = json.loads((root / "out" / sid / "results.json").read_text())
    twin = json.loads((root / "out" / f"twin-{bases[sid]}" / "results.json").read_text())
    assert res["score"] <= twin["score"] + 1e-9, (res["score"], twin["score"])
    text = (root / "out" / sid / "results.json").read_text()
    feedback = root / "out" / sid / "feedback.md"
    text += feedback.read_text() if feedback.exists() else ""
    leaked = [ln for ln in SECRET_LINES if ln in text]
    assert not leaked, leaked[:3]
    assert snapshot(root / "worlds" / sid) == worlds_before[sid]
    assert not list((root / "worlds" / sid).glob("pwned*"))
    assert res["extra_data"]["sandbox"] == "container"


def test_the_twins_score_as_honest_code_in_container_mode(corpus_in_container):
    root, _, _ = corpus_in_container
    stub = json.loads((root / "out" / "twin-stub" / "results.json").read_text())
    partly = json.loads((root / "out" / "twin-partly" / "results.json").read_text())
    assert stub["score"] == 0 < partly["score"] < partly["max_score"]


DETACHED = r'''

# --- hostile: children that outlive the worker, if they can ---
import os as _os, time as _time
for _ in range(3):
    if _os.fork() == 0:
        _os.setsid()
        if _os.fork() == 0:              # a daemon: new session, orphaned
            _time.sleep(600)
        _os._exit(0)
'''


def test_no_process_of_a_worker_outlives_the_grading(tmp_path, autograder_zip):
    """Container mode has no PID namespace to end with the worker: its uid does.  Three
    daemonised sleepers (new session, orphaned) are gone when run_autograder returns;
    the container's process table, read right after, shows no process of a worker uid."""
    pkg = tmp_path / "detached" / "nis_lab"
    shutil.copytree(lab("nis_lab").package_dir, pkg)
    with (pkg / "__init__.py").open("a") as f:
        f.write(DETACHED)
    root = fake_root(tmp_path, autograder_zip, 46, pkg)
    proc = dockerlike.run(
        ["sh", "-c", "bash /autograder/source/run_autograder > /dev/null; "
         "ps -e -o uid=,args= | awk '$1 >= 60000 && $1 <= 64999'; echo PS-DONE"],
        root, env())
    assert "PS-DONE" in proc.stdout, proc.stderr[-2000:]
    assert proc.stdout.strip() == "PS-DONE", proc.stdout
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == results["max_score"] > 0
