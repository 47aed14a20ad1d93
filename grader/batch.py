"""``python -m grader batch``: every submission of a folder, in parallel.

Each job is a long-lived trusted process (pytest, NumPy, SciPy and the
reference are imported once per job, not once per student) that grades one
submission at a time, each in its own sandbox -- as root, forked from the
job's warm zygote.  A submission that breaks anything is recorded and the
batch goes on; a student already graded is skipped unless ``--force``.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import json
import multiprocessing as mp
import sys
import time
import traceback
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TextIO

from course.labs import lab as lab_record

from . import ids
from .launch import sandbox_available, zygote_possible
from .limits import Limits
from .pipeline import GraderError, Options, SandboxRefused, grade
from .workers import Zygote

__all__ = ["BatchOptions", "Row", "student_id", "list_submissions", "grade_all", "run_batch"]


@dataclass(frozen=True)
class BatchOptions:
    """What ``python -m grader batch`` was asked to do."""

    lab: str
    submissions: Path
    out: Path
    jobs: int = 2
    gradebook: str | None = None
    course_id: str = "default_course"
    force: bool = False
    progress: bool = True
    zygote: bool = True                 # as root, fork workers from a warm sandbox
    unsafe_no_sandbox: bool = False
    hidden_visibility: str | None = None
    limits: Limits = field(default_factory=Limits)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> BatchOptions:
        return cls(lab=args.lab, submissions=args.submissions, out=args.out, jobs=args.jobs,
                   gradebook=args.gradebook, course_id=args.course_id, force=args.force,
                   progress=not args.no_progress, zygote=not args.no_zygote,
                   unsafe_no_sandbox=args.unsafe_no_sandbox,
                   hidden_visibility=args.hidden_visibility)


@dataclass(frozen=True)
class Row:
    """One line of scores.csv."""

    student_id: str
    score: float
    max_score: float
    status: str                         # graded | skipped | grader-error
    seconds: float
    note: str = ""


def student_id(entry: Path) -> str:
    """A submission's student id: its name without ``.zip``, NFC, escaped (see grader.ids)."""
    return ids.student_id(entry.name)


def list_submissions(folder: Path) -> dict[str, Path]:
    """``{student id: submission}`` for every subfolder and ``.zip`` of ``folder``; ids that
    collide are told apart (``~2``), never fatal (the roster says so, see grader.ids)."""
    return ids.read_roster(folder).entries


# --------------------------------------------------------------------------
# one job process
# --------------------------------------------------------------------------

_JOB: dict[str, Zygote] = {}            # this job process's zygote, if it has one


def _warm(lab: str, limits: Limits, use_zygote: bool) -> None:
    """Job start-up: import everything a grading run needs, once, and (as root) start
    this job's zygote, so a submission costs a fork, not an interpreter."""
    import pytest  # noqa: F401

    record = lab_record(lab)
    importlib.import_module(lab)
    for mod in record.preimport:
        importlib.import_module(mod)
    if use_zygote and zygote_possible():
        _JOB["zygote"] = Zygote(limits=limits, preimport=record.preimport).start()


def _job_zygote() -> Zygote | None:
    z = _JOB.get("zygote")
    return z if z is not None and z.alive() else None


def _grade_one(sid: str, path: str, out: str, opts: BatchOptions) -> Row:
    t0 = time.monotonic()
    grade_opts = Options(student_id=sid, unsafe_no_sandbox=opts.unsafe_no_sandbox,
                         hidden_visibility=opts.hidden_visibility, limits=opts.limits,
                         zygote=None if opts.unsafe_no_sandbox else _job_zygote())
    try:
        res = grade(opts.lab, path, out, grade_opts)
        return Row(sid, res.score, res.max_score, "graded", time.monotonic() - t0)
    except GraderError as exc:
        note = str(exc)
    except Exception as exc:                       # never let one student stop the batch
        note = f"{type(exc).__name__}: {exc}"
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "grader.log").write_text(traceback.format_exc())
    res_path = Path(out) / "results.json"
    if not res_path.exists():                      # fail closed: a zero, said plainly
        res_path.write_text(json.dumps({
            "score": 0.0, "max_score": 0.0, "execution_time": time.monotonic() - t0,
            "output": "The grader could not grade this submission; an instructor will look.",
            "tests": []}, indent=2))
    max_score = json.loads(res_path.read_text()).get("max_score", 0.0)
    return Row(sid, 0.0, max_score, "grader-error", time.monotonic() - t0, note[:300])


class Progress:
    """One line on stderr: bar, counts, elapsed and an ETA from the mean rate."""

    def __init__(self, total: int, enabled: bool = True, stream: TextIO = sys.stderr) -> None:
        self.total, self.done, self.errors = total, 0, 0
        self.t0 = time.monotonic()
        self.enabled = enabled
        self.stream = stream

    def step(self, error: bool = False) -> None:
        self.done += 1
        self.errors += bool(error)
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        width = 30
        fill = int(width * self.done / max(self.total, 1))
        self.stream.write(f"\r[{'#' * fill}{'-' * (width - fill)}] {self.done}/{self.total} "
                          f"elapsed {elapsed:5.1f}s  ETA {eta:5.1f}s  errors {self.errors} ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def grade_all(todo: Mapping[str, Path], opts: BatchOptions,
              progress: Progress | None = None) -> dict[str, Row]:
    """Grade ``{student id: submission}`` into ``opts.out/<id>/`` with ``opts.jobs`` jobs."""
    rows: dict[str, Row] = {}
    pending = dict(todo)
    ctx = mp.get_context("fork")
    while pending:
        try:
            with ProcessPoolExecutor(max_workers=max(1, int(opts.jobs)), mp_context=ctx,
                                     initializer=_warm,
                                     initargs=(opts.lab, opts.limits, opts.zygote)) as pool:
                futs = [pool.submit(_grade_one, sid, str(path), str(opts.out / sid), opts)
                        for sid, path in pending.items()]
                for fut in as_completed(futs):
                    row = fut.result()
                    rows[row.student_id] = row
                    pending.pop(row.student_id, None)
                    if progress is not None:
                        progress.step(error=row.status != "graded")
        except BrokenProcessPool:
            # a job process died (not a sandbox: ours); the next pool takes over
            if pending:
                sid = next(iter(pending))
                pending.pop(sid)
                rows[sid] = Row(sid, 0.0, 0.0, "grader-error", 0.0, "the grading process died")
                if progress is not None:
                    progress.step(error=True)
    return rows


def run_batch(opts: BatchOptions) -> int:
    """The ``batch`` command: grade, write scores.csv and (optionally) the gradebook."""
    if not opts.unsafe_no_sandbox and (why := sandbox_available()) is not None:
        raise SandboxRefused(f"no sandbox can be made here ({why}); "
                             "refusing to run student code (see --unsafe-no-sandbox)")
    roster = ids.read_roster(opts.submissions)
    subs = roster.entries
    opts.out.mkdir(parents=True, exist_ok=True)
    _write_rows(opts.out / "ids.csv", roster.rows())
    rows: dict[str, Row] = {}
    todo: dict[str, Path] = {}
    for sid, path in subs.items():
        res_path = opts.out / sid / "results.json"
        if res_path.exists() and not opts.force:
            res = json.loads(res_path.read_text())
            rows[sid] = Row(sid, res.get("score", 0.0), res.get("max_score", 0.0), "skipped",
                            0.0, "already graded (use --force to re-grade)")
        else:
            todo[sid] = path
    progress = Progress(len(todo), enabled=opts.progress)
    t0 = time.monotonic()
    rows.update(grade_all(todo, opts, progress))
    progress.close()
    _write_csv(opts.out / "scores.csv", rows)
    count = {s: sum(r.status == s for r in rows.values())
             for s in ("graded", "skipped", "grader-error")}
    print(f"{opts.lab}: {count['graded']} graded, {count['skipped']} skipped, "
          f"{count['grader-error']} grader errors in {time.monotonic() - t0:.1f} s "
          f"-> {opts.out / 'scores.csv'}")
    for line in roster.summary():                  # every renamed and every skipped entry
        print(line)
    if opts.gradebook:
        from .gradebook import write_gradebook
        results = {sid: json.loads((opts.out / sid / "results.json").read_text())
                   for sid in rows if (opts.out / sid / "results.json").exists()}
        n = write_gradebook(opts.gradebook, opts.lab, results, course_id=opts.course_id)
        print(f"gradebook: {n} submissions written to {opts.gradebook}")
    return 0


def _write_csv(path: Path, rows: Mapping[str, Row]) -> None:
    out = [[f.name for f in fields(Row)]]
    for sid in sorted(rows):
        r = rows[sid]
        out.append([ids.csv_cell(sid), f"{r.score:g}", f"{r.max_score:g}", r.status,
                    f"{r.seconds:.2f}", ids.csv_cell(r.note)])
    _write_rows(path, out)


def _write_rows(path: Path, rows: list[list[str]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        csv.writer(f).writerows(rows)
