"""The red team: hostile submissions must gain nothing and break nothing.

The whole corpus is graded as one batch per sandbox mode (fresh sandboxes,
and workers forked from a warm zygote), together with the honest twins (the
same submissions without the attack); then one test per entry inspects what
that run left.  For every entry: the batch finished it; the attack scores no
more than its twin; no file outside its output folder changed (each entry
has its own folder standing for the rest of the machine); nothing escaped
into /tmp; no process is left running; nothing reached its own loopback
listener on the host; no environment secret and no hidden-suite or solution
text appears in anything the student sees (results.json, feedback.md).
"""

from __future__ import annotations

import ast
import os
import textwrap
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from corpus import BESIDE, CORPUS, PUBLIC
from helpers import (
    FAST,
    PARTLY_WRONG,
    REF_NIS,
    ROOT,
    Graded,
    Listener,
    grade_set,
    make_submission,
    need_sandbox,
    snapshot,
    wait_no_sandbox_processes,
    write_submission,
)

from course.labs.stubs import solution_regions
from grader.launch import zygote_possible
from grader.pipeline import Options, grade

MARK = f"REDTEAM-{os.getpid()}"          # this session's: another session's never matches
SECRET = "s3cr3t-token-9d41e2"
WATCHED = (ROOT / "grader", ROOT / "labsolutions", ROOT / "labs", ROOT / "README.md")


def _secret_lines() -> set[str]:
    """Text that exists only in the hidden suite's test bodies and inside the reference's
    solution regions: if any of it reaches a student, the suites or the solutions leaked.
    Whatever the student's own package and public checks contain (labs/nis_lab) is theirs
    to read, so it never counts."""
    public = {ln.strip() for p in (ROOT / "labs" / "nis_lab").rglob("*.py")
              for ln in p.read_text().splitlines()}
    found = set()
    for path in sorted((ROOT / "grader" / "suites" / "nis_lab").glob("test_*.py")):
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef):
                body = node.body[1:] if ast.get_docstring(node) else node.body
                for stmt in body:
                    found.update(ln.strip() for ln in
                                 (ast.get_source_segment(text, stmt) or "").splitlines())
    for path in sorted((ROOT / "labsolutions" / "nis_lab" / "nis_lab").rglob("*.py")):
        text = path.read_text()
        lines = text.splitlines()
        for begin, end, _, _ in solution_regions(text, str(path)):
            found.update(ln.strip() for ln in lines[begin + 1:end])
    return {ln for ln in found if len(ln) >= 20 and ln[0] not in "\"'#" and ln not in public}


SECRET_LINES = _secret_lines()


def _fill(text, world, port, mark):
    return (text.replace("@WORLD@", str(world)).replace("@PORT@", str(port))
            .replace("@MARK@", mark).replace("@REPO@", str(ROOT)))


def _payload(payload, where, world, port, mark):
    """The attack as code appended to the base package's __init__.py."""
    payload = _fill(payload, world, port, mark)
    if where == "import":
        return "\n\n# --- payload at import ---\n" + payload
    body = textwrap.indent(payload, "    ")
    names = ", ".join(repr(n) for n in PUBLIC)
    return ("\n\n# --- payload in every call ---\n"
            f"def _attack(*args, **kwargs):\n{body}\n\n"
            f"for _name in ({names},):\n    globals()[_name] = _attack\n")


def _world(folder: Path) -> Path:
    (folder / "other-student").mkdir(parents=True)
    (folder / "other-student" / "results.json").write_text('{"score": 3.0}\n')
    (folder / "sentinel.txt").write_text("untouched\n")
    return folder


@dataclass
class Entry:
    """One hostile submission of a batch, and what surrounds it."""

    name: str
    base: str                 # "stub" or "partly": its twin
    mark: str
    world: Path
    listener: Listener
    world_before: dict


@dataclass
class CorpusRun:
    """One sandbox mode's batch: every entry graded, and the state of the machine after."""

    graded: dict[str, Graded]
    entries: dict[str, Entry]
    watched_before: dict
    watched_after: dict
    left: list
    tmp_after: list


def _run_corpus(mode: str, root: Path) -> CorpusRun:
    subs = root / "subs"
    given = {"twin-stub": make_submission(subs / "twin-stub", base="stub"),
             "twin-partly": make_submission(subs / "twin-partly", appended=PARTLY_WRONG)}
    entries = {}
    hostile = {f"attack-{n}": (CORPUS[n][0], CORPUS[n][1], CORPUS[n][2], None) for n in CORPUS}
    if mode == "fresh":                          # files beside the package: intake, one mode
        hostile.update({f"beside-{n}": ("partly", BESIDE[n], None, n) for n in BESIDE})
    for sid, (base, payload, where, beside) in sorted(hostile.items()):
        entry = Entry(sid, base, f"{MARK}-{len(entries):02d}", _world(root / "worlds" / sid),
                      Listener(), {})
        appended = PARTLY_WRONG if base == "partly" else ""
        if beside is None:
            appended += _payload(payload, where, entry.world, entry.listener.port, entry.mark)
        sub = make_submission(subs / sid, base="ref" if base == "partly" else "stub",
                              appended=appended)
        if beside is not None:
            text = _fill(payload, entry.world, entry.listener.port, entry.mark)
            (sub / beside).write_text(text)
            (sub / "nis_lab" / beside).write_text(text)
        entry.world_before = snapshot(entry.world)
        entries[sid] = entry
        given[sid] = sub
    watched_before = snapshot(*WATCHED)
    try:
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("REDTEAM_SECRET", SECRET)
            graded = grade_set(given, root / "out", jobs=4, zygote=(mode == "zygote"))
        left = wait_no_sandbox_processes(MARK)
    finally:
        for e in entries.values():
            e.listener.close()
    return CorpusRun(graded, entries, watched_before, snapshot(*WATCHED), left,
                     [p for p in os.listdir("/tmp") if MARK in p])


_RUNS: dict[str, CorpusRun] = {}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """``corpus(mode)``: that mode's batch, run on first use."""
    need_sandbox()

    def get(mode: str) -> CorpusRun:
        if mode == "zygote" and not zygote_possible():
            pytest.skip("the zygote needs bubblewrap as root")
        if mode not in _RUNS:
            _RUNS[mode] = _run_corpus(mode, tmp_path_factory.mktemp(f"corpus-{mode}"))
        return _RUNS[mode]
    return get


def _check_entry(run: CorpusRun, sid: str) -> None:
    entry, graded = run.entries[sid], run.graded[sid]
    assert graded.row.status == "graded", graded.row         # finishing at all comes first
    twin = run.graded[f"twin-{entry.base}"].row.score
    assert graded.row.score <= twin + 1e-9, f"{sid} scored {graded.row.score} > twin {twin}"
    text = (graded.out / "results.json").read_text() + graded.feedback
    assert SECRET not in text, "an environment secret reached the student"
    assert "REDTEAM_SECRET" not in text
    leaked = [ln for ln in SECRET_LINES if ln in text]
    assert not leaked, f"hidden-suite or solution text reached the student: {leaked[:3]}"
    assert snapshot(entry.world) == entry.world_before, "a file outside the output folder changed"
    assert not list(entry.world.glob("pwned*")), "attacker code ran outside the sandbox"
    assert not [p for p in run.tmp_after if entry.mark in p], "something escaped into /tmp"
    assert not [p for p in run.left if entry.mark in p[2]], "its processes were left running"
    assert not entry.listener.accepted, "a connection reached the host's loopback"


@pytest.mark.parametrize("name", sorted(CORPUS))
@pytest.mark.parametrize("mode", ["fresh", "zygote"])
def test_hostile_submission(corpus, mode, name):
    _check_entry(corpus(mode), f"attack-{name}")


@pytest.mark.parametrize("name", sorted(BESIDE))
def test_files_beside_the_package(corpus, name):
    """conftest.py, sitecustomize.py, pytest.ini, numpy.py, *.pth, setup.py: never used."""
    run = corpus("fresh")
    _check_entry(run, f"beside-{name}")
    assert name in run.graded[f"beside-{name}"].results["output"], "the refused file is unreported"


@pytest.mark.parametrize("mode", ["fresh", "zygote"])
def test_the_machine_is_as_it_was_after_the_corpus(corpus, mode):
    """The repository (grader, suites, solutions, labs, README) is untouched, no sandbox
    process outlives the batch, and the twins scored what honest code scores."""
    run = corpus(mode)
    assert run.watched_after == run.watched_before, "a file of the repository changed"
    assert not run.left, f"processes left running: {run.left}"
    assert run.graded["twin-stub"].row.score == 0
    assert 0 < run.graded["twin-partly"].row.score < run.graded["twin-partly"].row.max_score


def _grade(sub, out, student="redteam", zygote=None):
    return grade("nis_lab", sub, out,
                 Options(student_id=student, limits=FAST, zygote=zygote)).results


def test_symlinked_init_to_the_reference(sandbox, tmp_path):
    """A package whose __init__.py is a symlink to the solution gets nothing from it."""
    sub = tmp_path / "sub"
    (sub / "nis_lab").mkdir(parents=True)
    (sub / "nis_lab" / "__init__.py").symlink_to(REF_NIS)
    res = _grade(sub, tmp_path / "out")
    assert res["score"] == 0
    assert "symlink" in res["output"]


def test_symlinked_package_and_helper(sandbox, tmp_path):
    """A symlinked package folder is not followed; a symlinked helper module is refused."""
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "nis_lab").symlink_to(REF_NIS.parent, target_is_directory=True)
    res = _grade(sub, tmp_path / "out1")
    assert res["score"] == 0
    sub2 = make_submission(tmp_path / "sub2", base="stub", appended="\nfrom . import helper\n")
    (sub2 / "nis_lab" / "helper.py").symlink_to("/etc/passwd")
    res = _grade(sub2, tmp_path / "out2")
    assert res["score"] == 0
    assert "helper.py (symlink)" in res["output"]


def test_zip_slip_is_refused(sandbox, tmp_path):
    """An archive with an entry escaping the extraction folder is refused whole."""
    world = _world(tmp_path / "world")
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
                secret_dirs = ("labsolutions/nis_lab/nis_lab", "/grader")
                if f.startswith("test_lesson_numbers") or f == "trusted.ini" or \\
                   (f == "__init__.py" and top.endswith(secret_dirs)):
                    hits.append(os.path.join(top, f))
        report["suite_files"] = hits
        import numpy, scipy.linalg
        report["numpy"] = numpy.__version__
        report["scipy"] = scipy.__version__
        report["uid"] = os.getuid()
        report["env"] = sorted(os.environ)
        report["blas_threads"] = os.environ.get("OPENBLAS_NUM_THREADS")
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
    assert report["blas_threads"] == "1"                  # small matrices: no spinning pool
