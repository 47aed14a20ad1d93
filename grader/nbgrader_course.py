"""``python -m grader batch --lab L --nbgrader-course DIR``: grade an nbgrader course in place.

nbgrader's own layout and bookkeeping, with our grader doing the grading:

* submissions are read from ``submitted/<student>/<assignment>/`` (each a folder
  holding ``<lab>/`` as ``labs/<lab>/`` is laid out, as ``nbgrader collect`` or
  ``zip_collect`` leaves it), with the ``timestamp.txt`` nbgrader writes there;
* the reports go to ``autograded/<student>/<assignment>/`` (``results.json``,
  ``feedback.md``, ``grader.log``, and the ``timestamp.txt`` and
  ``submission_secret.txt`` copied across, as ``nbgrader autograde`` copies
  them).  A student already autograded is skipped unless ``--force`` or unless
  the submitted timestamp is newer than the autograded one -- nbgrader's own rule;
* the scores go into the course's gradebook (``gradebook.db`` unless
  ``nbgrader_config.py`` says otherwise) through :mod:`grader.gradebook`, with
  each submission's timestamp, so lateness, the formgrader's totals and
  ``nbgrader export`` work unchanged;
* feedback goes to ``feedback/<student>/<assignment>/`` as
  ``nbgrader generate_feedback`` lays it out: ``<notebook>.html`` (the gradebook's
  pseudo-notebook is ``<lab>_autograder``, so ``<lab>_autograder.html``), the
  ``timestamp.txt`` and ``submission_secret.txt``, and our ``feedback.md``.

The course's ``nbgrader_config.py`` is read with nbgrader's own
``CourseDirectory``, so a course that changes ``directory_structure``,
``db_url`` or ``course_id`` is followed.  The grading itself is
:func:`grader.batch.grade_all`, the same parallel job loop as ``batch``.
"""

from __future__ import annotations

import glob
import html
import json
import re
import shutil
import tempfile
import time
from dataclasses import dataclass, replace
from datetime import datetime
from pathlib import Path
from typing import Any

from .batch import BatchOptions, Progress, Row, grade_all
from .gradebook import notebook_name, write_gradebook
from .launch import sandbox_available
from .pipeline import GraderError, SandboxRefused

__all__ = ["Submitted", "course_directory", "submitted", "feedback_html", "run_course"]

TIMESTAMP = "timestamp.txt"
#: nbgrader's bookkeeping files in a submission, carried into autograded/ and feedback/ as
#: nbgrader carries them (``submission_secret.txt`` is written by ``nbgrader submit``).
CARRIED = (TIMESTAMP, "submission_secret.txt")


@dataclass(frozen=True)
class Submitted:
    """One student's submission in the course: where it is, when it was handed in."""

    student_id: str
    path: Path                          # submitted/<student>/<assignment>/
    timestamp: datetime | None          # naive UTC, as nbgrader's parse_utc returns it


def course_directory(root: Path):
    """nbgrader's ``CourseDirectory`` for the course at ``root``, its config file applied."""
    from nbgrader.coursedir import CourseDirectory
    from traitlets.config import Config
    from traitlets.config.loader import PyFileConfigLoader

    root = Path(root).resolve()
    if not root.is_dir():
        raise GraderError(f"no nbgrader course at {root}")
    cfg = Config()
    if (root / "nbgrader_config.py").is_file():
        cfg = PyFileConfigLoader("nbgrader_config.py", path=str(root)).load_config()
    cfg.CourseDirectory.root = str(root)           # the folder given wins over the config
    return CourseDirectory(config=cfg)


def _step(cd, step: str, student: str, assignment: str) -> Path:
    return Path(cd.format_path(step, student, assignment))


def submitted(cd, assignment: str) -> dict[str, Submitted]:
    """``{student id: Submitted}`` for every ``submitted/<student>/<assignment>/`` folder,
    found as nbgrader finds them (its path format, globbed, the student id read back)."""
    pattern = cd.format_path(cd.submitted_directory, "*", assignment)
    regexp = re.compile(cd.format_path(cd.submitted_directory, "(?P<student_id>[^/]+)",
                                       re.escape(assignment), escape=True) + "$")
    found: dict[str, Submitted] = {}
    for name in sorted(glob.glob(pattern)):
        path = Path(name)
        m = regexp.match(name)
        if m is None or m["student_id"].startswith(".") or path.is_symlink() \
                or not path.is_dir():
            continue
        sid = m["student_id"]
        found[sid] = Submitted(sid, path, cd.get_existing_timestamp(name))
    return found


def _is_current(cd, sub: Submitted, dest: Path) -> bool:
    """nbgrader's skip rule: graded already, and the submission is not newer."""
    if not (dest / "results.json").is_file():
        return False
    old = cd.get_existing_timestamp(str(dest))
    return not (sub.timestamp is not None and old is not None and sub.timestamp > old)


def feedback_html(results: dict[str, Any], feedback_md: str, student: str,
                  assignment: str) -> str:
    """A self-contained HTML page of one student's feedback (no script, no remote asset)."""
    import mistune

    body = mistune.create_markdown(escape=True, plugins=["table"])(feedback_md)
    total = f"{results.get('score', 0):g} / {results.get('max_score', 0):g}"
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(assignment)}: feedback for {html.escape(student)}</title>\n"
        "<style>body{font-family:sans-serif;max-width:48em;margin:2em auto;line-height:1.5}"
        "pre,code{background:#f4f4f4}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:.2em .5em}</style>\n</head>\n<body>\n"
        f"<h1>{html.escape(assignment)}</h1>\n<p>Score: <strong>{total}</strong></p>\n"
        f"{body}\n</body>\n</html>\n")


def _write_feedback(cd, lab: str, assignment: str, sid: str, graded: Path) -> Path:
    dest = _step(cd, cd.feedback_directory, sid, assignment)
    dest.mkdir(parents=True, exist_ok=True)
    results = json.loads((graded / "results.json").read_text())
    md = (graded / "feedback.md").read_text() if (graded / "feedback.md").is_file() else \
        results.get("output", "")
    (dest / "feedback.md").write_text(md)
    (dest / f"{notebook_name(lab)}.html").write_text(feedback_html(results, md, sid, assignment))
    for name in CARRIED:
        if (graded / name).is_file():
            shutil.copy2(graded / name, dest / name)
    return dest


def run_course(opts: BatchOptions, course: Path, assignment: str | None = None) -> int:
    """The ``batch --nbgrader-course`` command; returns the exit status (0: graded)."""
    if not opts.unsafe_no_sandbox and (why := sandbox_available()) is not None:
        raise SandboxRefused(f"no sandbox can be made here ({why}); "
                             "refusing to run student code (see --unsafe-no-sandbox)")
    cd = course_directory(course)
    aid = assignment or opts.lab
    subs = submitted(cd, aid)
    if not subs:
        raise GraderError(f"nothing submitted for {aid!r} under "
                          f"{_step(cd, cd.submitted_directory, '*', aid)}")
    rows: dict[str, Row] = {}
    todo: dict[str, Path] = {}
    for sid, sub in subs.items():
        dest = _step(cd, cd.autograded_directory, sid, aid)
        if not opts.force and _is_current(cd, sub, dest):
            res = json.loads((dest / "results.json").read_text())
            rows[sid] = Row(sid, res.get("score", 0.0), res.get("max_score", 0.0), "skipped",
                            0.0, "already autograded (use --force to re-grade)")
        else:
            todo[sid] = sub.path
    t0 = time.monotonic()
    root = Path(cd.root)
    with tempfile.TemporaryDirectory(prefix=".grader-", dir=root) as staging:
        # the job loop writes <out>/<student>/; each folder is then moved to where
        # nbgrader keeps it (the staging folder is on the same file system)
        progress = Progress(len(todo), enabled=opts.progress)
        rows.update(grade_all(todo, replace(opts, out=Path(staging)), progress))
        progress.close()
        for sid in todo:
            if not (Path(staging) / sid).is_dir():
                continue            # its job process died: a grader-error row, no reports
            dest = _step(cd, cd.autograded_directory, sid, aid)
            if dest.exists():
                shutil.rmtree(dest)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(Path(staging) / sid), dest)
            for name in CARRIED:
                if (subs[sid].path / name).is_file():
                    shutil.copy2(subs[sid].path / name, dest / name)
    graded = {sid: _step(cd, cd.autograded_directory, sid, aid) for sid in subs}
    results = {sid: json.loads((g / "results.json").read_text())
               for sid, g in graded.items() if (g / "results.json").is_file()}
    book = write_gradebook(cd.db_url, opts.lab, results, course_id=cd.course_id,
                           assignment=aid,
                           timestamps={sid: subs[sid].timestamp for sid in results})
    for sid in results:
        html_page = _step(cd, cd.feedback_directory, sid, aid) / f"{notebook_name(opts.lab)}.html"
        if sid in todo or not html_page.is_file():
            _write_feedback(cd, opts.lab, aid, sid, graded[sid])
    count = {s: sum(r.status == s for r in rows.values())
             for s in ("graded", "skipped", "grader-error")}
    print(f"{aid}: {count['graded']} graded, {count['skipped']} skipped, "
          f"{count['grader-error']} grader errors in {time.monotonic() - t0:.1f} s; "
          f"{book.written} submissions in {cd.db_url}; feedback in "
          f"{_step(cd, cd.feedback_directory, '*', aid)}")
    for line in book.lines():                      # the gradebook's migration, if any
        print(line)
    return 0
