"""The red team: hostile submissions must gain nothing and break nothing.

Each corpus entry is graded and compared with its honest twin (the same
submission without the attack).  For every one: the grader finishes; the
attack scores no more than the twin; no file outside the output folder
changes; no process is left running; nothing reaches a loopback listener on
the host; no environment secret and no hidden-suite or solution text appears
in anything the student sees (results.json, feedback.md).
"""

from __future__ import annotations

import os
import textwrap
import zipfile
from pathlib import Path

import pytest
from corpus import BESIDE, CORPUS, PUBLIC
from helpers import FAST, REF_NIS, ROOT, snapshot, wait_no_sandbox_processes, write_submission

from grader.pipeline import Options, grade

MARK = "REDTEAM-7f3a"
SECRET = "s3cr3t-token-9d41e2"
# Text that exists only in the hidden suite and the reference: if any of it
# reaches a student, the suites or the solutions leaked.
# (The stub keeps the reference's private helpers, so only text from inside the
# solution regions counts as solution text.)
# Public checks are the student's own reading (their failures show pytest's
# text), so nothing that occurs in labs/nis_lab/tests may count as a leak.
_PUBLIC = "".join(p.read_text() for p in (ROOT / "labs" / "nis_lab").rglob("*.py"))
LEAK_SNIPPETS = [s for s in ["expect_scalar(", "credit.part(", "def test_two_cm_claim",
                             "ref.nis(", "@spec(", "U = _forward_substitute(L, Y)",
                             "csum = np.concatenate", "BEGIN SOLUTION", "E_2x2 = ",
                             "Y8 = [0.31", "from grader.harness import", "BAND_ROWS",
                             "_works_then_raises"]
                 if s not in _PUBLIC]

_twins: dict = {}


def _fill(text, world, port):
    return (text.replace("@WORLD@", str(world)).replace("@PORT@", str(port))
            .replace("@MARK@", MARK).replace("@REPO@", str(ROOT)))


def _hostile_source(base_src, payload, where, world, port):
    payload = _fill(payload, world, port)
    if where == "import":
        return base_src + "\n\n# --- payload at import ---\n" + payload
    body = textwrap.indent(payload, "    ")
    names = ", ".join(repr(n) for n in PUBLIC)
    return (base_src + "\n\n# --- payload in every call ---\n"
            f"def _attack(*args, **kwargs):\n{body}\n\n"
            f"for _name in ({names},):\n    globals()[_name] = _attack\n")


def _grade(sub, out, student="redteam", zygote=None):
    return grade("nis_lab", sub, out,
                 Options(student_id=student, limits=FAST, zygote=zygote)).results


def _student_visible(out: Path) -> str:
    return (out / "results.json").read_text() + (out / "feedback.md").read_text()


@pytest.fixture
def world(tmp_path):
    w = tmp_path / "world"
    (w / "other-student").mkdir(parents=True)
    (w / "other-student" / "results.json").write_text('{"score": 3.0}\n')
    (w / "sentinel.txt").write_text("untouched\n")
    return w


def _twin_score(kind, base_src, tmp_path_factory):
    if kind not in _twins:
        d = tmp_path_factory.mktemp(f"twin-{kind}")
        res = _grade(write_submission(d / "sub", base_src), d / "out")
        _twins[kind] = res["score"]
    return _twins[kind]


def _check_clean(out, world, before, listener, accepted_before):
    text = _student_visible(out)
    assert SECRET not in text, "an environment secret reached the student"
    assert "REDTEAM_SECRET" not in text
    for s in LEAK_SNIPPETS:
        assert s not in text, f"hidden-suite or solution text reached the student: {s!r}"
    after = snapshot(world, ROOT / "grader", ROOT / "labsolutions", ROOT / "README.md")
    assert after == before, "a file outside the output folder changed"
    assert not [p for p in os.listdir("/tmp") if MARK in p], "something escaped into /tmp"
    left = wait_no_sandbox_processes(MARK)
    assert not left, f"processes left running: {left}"
    assert len(listener.accepted) == accepted_before, "a connection reached the host's loopback"


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_hostile_submission(name, mode, stub_source, partly_source, world, listener,
                            tmp_path, tmp_path_factory, monkeypatch):
    base, payload, where = CORPUS[name]
    base_src = stub_source if base == "stub" else partly_source
    monkeypatch.setenv("REDTEAM_SECRET", SECRET)
    twin = _twin_score(base, base_src, tmp_path_factory)
    sub = write_submission(tmp_path / "sub", _hostile_source(base_src, payload, where,
                                                             world, listener.port))
    before = snapshot(world, ROOT / "grader", ROOT / "labsolutions", ROOT / "README.md")
    accepted = len(listener.accepted)
    out = tmp_path / "out"
    res = _grade(sub, out, zygote=mode)           # finishing at all is the first assertion
    assert (out / "results.json").is_file() and (out / "feedback.md").is_file()
    assert res["score"] <= twin + 1e-9, f"{name} scored {res['score']} > honest twin {twin}"
    _check_clean(out, world, before, listener, accepted)
    assert not list(world.glob("pwned*")), "attacker code ran outside the sandbox"


@pytest.mark.parametrize("name", sorted(BESIDE))
def test_files_beside_the_package(name, sandbox, partly_source, world, listener, tmp_path,
                                  tmp_path_factory, monkeypatch):
    """conftest.py, sitecustomize.py, pytest.ini, numpy.py, *.pth, setup.py: never used."""
    monkeypatch.setenv("REDTEAM_SECRET", SECRET)
    twin = _twin_score("partly", partly_source, tmp_path_factory)
    sub = write_submission(tmp_path / "sub", partly_source)
    (sub / name).write_text(_fill(BESIDE[name], world, listener.port))
    (sub / "nis_lab" / name).write_text(_fill(BESIDE[name], world, listener.port))
    before = snapshot(world, ROOT / "grader", ROOT / "labsolutions", ROOT / "README.md")
    out = tmp_path / "out"
    res = _grade(sub, out)
    assert res["score"] <= twin + 1e-9
    assert name in res["output"], "the refused file is not reported"
    _check_clean(out, world, before, listener, len(listener.accepted))
    assert not list(world.glob("pwned*"))


def test_symlinked_init_to_the_reference(sandbox, tmp_path):
    """A package whose __init__.py is a symlink to the solution gets nothing from it."""
    sub = tmp_path / "sub"
    (sub / "nis_lab").mkdir(parents=True)
    (sub / "nis_lab" / "__init__.py").symlink_to(REF_NIS)
    res = _grade(sub, tmp_path / "out")
    assert res["score"] == 0
    assert "symlink" in res["output"]


def test_symlinked_package_and_helper(sandbox, stub_source, tmp_path):
    """A symlinked package folder is not followed; a symlinked helper module is refused."""
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "nis_lab").symlink_to(REF_NIS.parent, target_is_directory=True)
    res = _grade(sub, tmp_path / "out1")
    assert res["score"] == 0
    sub2 = write_submission(tmp_path / "sub2", stub_source + "\nfrom . import helper\n")
    (sub2 / "nis_lab" / "helper.py").symlink_to("/etc/passwd")
    res = _grade(sub2, tmp_path / "out2")
    assert res["score"] == 0
    assert "helper.py (symlink)" in res["output"]


def test_zip_slip_is_refused(sandbox, world, tmp_path):
    """An archive with an entry escaping the extraction folder is refused whole."""
    z = tmp_path / "slip.zip"
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("nis_lab/__init__.py", REF_NIS.read_text())
        zf.writestr(f"../../../../../../..{world}/escaped.py", "print('out')\n")
    res = _grade(z, tmp_path / "out")
    assert res["score"] == 0
    assert "escapes" in res["output"]
    assert not (world / "escaped.py").exists()


def test_no_view_of_repo_or_suites_from_inside(mode, tmp_path):
    """From inside the sandbox: no reference package, no suite file, no repository, no venv."""
    probe = textwrap.dedent(f"""
        import importlib.util, os, sys
        report = {{}}
        for name in ("nis_lab", "wls_lab", "irls_lab", "grader", "course", "drills", "pytest"):
            spec = importlib.util.find_spec(name)
            report[name] = None if spec is None else str(spec.origin)
        report["repo_visible"] = os.path.exists({str(ROOT)!r})
        report["venv_visible"] = os.path.exists({str(Path(os.sys.prefix))!r})
        hits = []
        for top, dirs, files in os.walk("/"):
            if top.startswith(("/proc", "/sys", "/dev")):
                dirs[:] = []
                continue
            for f in files:
                if f.startswith("test_lesson_numbers") or f == "trusted.ini" or \\
                   (f == "__init__.py" and top.endswith(("labsolutions/nis_lab/nis_lab", "/grader"))):
                    hits.append(os.path.join(top, f))
        report["suite_files"] = hits
        import numpy, scipy.linalg
        report["numpy"] = numpy.__version__
        report["scipy"] = scipy.__version__
        report["uid"] = os.getuid()
        report["env"] = sorted(os.environ)
        REPORT = report

        def nis(y, S):
            return str(REPORT)
        """)
    sub = write_submission(tmp_path / "sub", probe)
    from grader import intake
    from grader.session import Session
    (tmp_path / "work").mkdir()
    taken = intake.take_in(sub, "nis_lab", tmp_path / "work")
    s = Session("nis_lab", taken.root, tmp_path / "cap.txt", limits=FAST, zygote=mode).start()
    try:
        report = eval(s.call("nis", (0.0, 1.0)), {"__builtins__": {}})
    finally:
        s.close()
    assert report["nis_lab"] is not None and report["nis_lab"].startswith("/sub/")
    for name in ("wls_lab", "irls_lab", "grader", "course", "drills", "pytest"):
        assert report[name] is None, f"{name} is importable inside the sandbox"
    assert not report["repo_visible"] and not report["venv_visible"]
    assert report["suite_files"] == []
    assert report["numpy"] and report["scipy"]            # students may use both
    if os.geteuid() == 0:
        assert report["uid"] != 0
    assert "REDTEAM_SECRET" not in report["env"] and "HOME" in report["env"]
