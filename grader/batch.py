"""``python -m grader batch``: every submission of a folder, in parallel.

Each job is a long-lived trusted process (pytest, NumPy, SciPy and the
reference are imported once per job, not once per student) that grades one
submission at a time, each in its own fresh sandbox.  A submission that
breaks anything is recorded and the batch goes on; a student already graded
is skipped unless ``--force``.
"""

from __future__ import annotations

import csv
import json
import multiprocessing as mp
import re
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from .runner import GraderError, Options, SandboxRefused, grade
from .sandbox import sandbox_available

SAFE_ID = re.compile(r"[^A-Za-z0-9._@+-]")


def student_id(entry: Path) -> str:
    name = entry.name[:-4] if entry.name.endswith(".zip") else entry.name
    sid = SAFE_ID.sub("_", name).strip("._") or "student"
    return sid[:120]


def list_submissions(folder: Path):
    subs = []
    for p in sorted(Path(folder).iterdir()):
        if p.name.startswith(".") or p.is_symlink():
            continue
        if p.is_dir() or (p.is_file() and p.suffix == ".zip"):
            subs.append(p)
    ids = {}
    for p in subs:
        sid = student_id(p)
        if sid in ids:
            raise GraderError(f"two submissions map to the student id {sid!r}: "
                              f"{ids[sid].name} and {p.name}")
        ids[sid] = p
    return ids


_JOB = {}


def _warm(lab, use_zygote=True):
    """Job start-up: import everything a grading run needs, once, and (as root)
    start this job's zygote, so a submission costs a fork, not an interpreter."""
    import importlib

    import pytest  # noqa: F401
    import scipy.linalg  # noqa: F401
    import scipy.stats  # noqa: F401
    from .runner import suite_config
    from .sandbox import Zygote, zygote_possible

    importlib.import_module(lab)
    if use_zygote and zygote_possible():
        _JOB["zygote"] = Zygote(preimport=suite_config(lab)["preimport"]).start()


def _job_zygote():
    z = _JOB.get("zygote")
    return z if z is not None and z.alive() else None


def _grade_one(lab, sid, path, out, unsafe, visibility):
    t0 = time.monotonic()
    opts = Options(student_id=sid, unsafe_no_sandbox=unsafe, hidden_visibility=visibility,
                   zygote=None if unsafe else _job_zygote())
    try:
        res = grade(lab, path, out, opts)
        return {"student_id": sid, "score": res["score"], "max_score": res["max_score"],
                "status": "graded", "seconds": time.monotonic() - t0, "note": ""}
    except GraderError as exc:
        status, note = "grader-error", str(exc)
    except Exception as exc:                       # never let one student stop the batch
        status, note = "grader-error", f"{type(exc).__name__}: {exc}"
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "grader.log").write_text(traceback.format_exc())
    res_path = Path(out) / "results.json"
    if not res_path.exists():                      # fail closed: a zero, said plainly
        res_path.write_text(json.dumps({
            "score": 0.0, "max_score": 0.0, "execution_time": time.monotonic() - t0,
            "output": "The grader could not grade this submission; an instructor will look.",
            "tests": []}, indent=2))
    res = json.loads(res_path.read_text())
    return {"student_id": sid, "score": 0.0, "max_score": res.get("max_score", 0.0),
            "status": status, "seconds": time.monotonic() - t0, "note": note[:300]}


class Progress:
    """One line on stderr: bar, counts, elapsed and an ETA from the mean rate."""

    def __init__(self, total, enabled=True, stream=sys.stderr):
        self.total, self.done, self.errors = total, 0, 0
        self.t0 = time.monotonic()
        self.enabled = enabled
        self.stream = stream

    def step(self, error=False):
        self.done += 1
        self.errors += bool(error)
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.t0
        rate = elapsed / self.done if self.done else 0.0
        eta = rate * (self.total - self.done)
        width = 30
        fill = int(width * self.done / max(self.total, 1))
        self.stream.write(f"\r[{'#' * fill}{'-' * (width - fill)}] {self.done}/{self.total} "
                          f"elapsed {elapsed:5.1f}s  ETA {eta:5.1f}s  errors {self.errors} ")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def run_batch(args) -> int:
    lab = args.lab
    if not args.unsafe_no_sandbox and sandbox_available() is not None:
        raise SandboxRefused(f"no sandbox can be made here ({sandbox_available()}); "
                             "refusing to run student code (see --unsafe-no-sandbox)")
    subs = list_submissions(args.submissions)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, todo = {}, []
    for sid, path in subs.items():
        res_path = out / sid / "results.json"
        if res_path.exists() and not args.force:
            res = json.loads(res_path.read_text())
            rows[sid] = {"student_id": sid, "score": res.get("score", 0.0),
                         "max_score": res.get("max_score", 0.0), "status": "skipped",
                         "seconds": 0.0, "note": "already graded (use --force to re-grade)"}
        else:
            todo.append((sid, path))
    progress = Progress(len(todo), enabled=not args.no_progress)
    t0 = time.monotonic()
    jobs = max(1, int(args.jobs))
    pending = list(todo)
    while pending:
        ctx = mp.get_context("fork")
        try:
            with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_warm,
                                     initargs=(lab,)) as pool:
                futs = {pool.submit(_grade_one, lab, sid, str(path), str(out / sid),
                                    args.unsafe_no_sandbox, args.hidden_visibility): sid
                        for sid, path in pending}
                for fut in as_completed(futs):
                    row = fut.result()
                    rows[row["student_id"]] = row
                    pending = [(s, p) for s, p in pending if s != row["student_id"]]
                    progress.step(error=row["status"] != "graded")
        except BrokenProcessPool:
            # a job process died (not a sandbox: ours); the next pool takes over
            if pending:
                sid, _ = pending.pop(0)
                rows[sid] = {"student_id": sid, "score": 0.0, "max_score": 0.0,
                             "status": "grader-error", "seconds": 0.0,
                             "note": "the grading process died"}
                progress.step(error=True)
    progress.close()
    wall = time.monotonic() - t0
    _write_csv(out / "scores.csv", rows)
    graded = sum(r["status"] == "graded" for r in rows.values())
    errors = sum(r["status"] == "grader-error" for r in rows.values())
    skipped = sum(r["status"] == "skipped" for r in rows.values())
    print(f"{lab}: {graded} graded, {skipped} skipped, {errors} grader errors "
          f"in {wall:.1f} s -> {out / 'scores.csv'}")
    if args.gradebook:
        from .gradebook import write_gradebook
        results = {sid: json.loads((out / sid / "results.json").read_text())
                   for sid in rows if (out / sid / "results.json").exists()}
        n = write_gradebook(args.gradebook, lab, results, course_id=args.course_id)
        print(f"gradebook: {n} submissions written to {args.gradebook}")
    return 0


def _write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["student_id", "score", "max_score", "status", "seconds", "note"])
        for sid in sorted(rows):
            r = rows[sid]
            w.writerow([sid, f"{r['score']:g}", f"{r['max_score']:g}", r["status"],
                        f"{r['seconds']:.2f}", r["note"]])
