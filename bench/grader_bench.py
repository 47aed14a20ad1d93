"""Benchmark the grader against ``nbgrader autograde`` on the same machine, in the same run.

Not a test: it measures and returns rows (``bench/common.py``); ``make bench``
prints them.  For each lab it makes copies of the reference solution and of
a typical partly-wrong submission, then measures

* ``python -m grader grade`` run cold: a fresh process per submission,
  sandboxed (median);
* ``nbgrader autograde`` on the equivalent notebook assignment -- the same
  package in the solution cell (written out and imported as the package it
  is) and the lab's public checks as grade cells -- as the anchor;

and, for nis_lab, ``python -m grader batch --jobs 2`` over many submissions
against nbgrader's per-notebook time.

The grader runs as an installed tool does, with its caches: Python's bytecode
and the reference answers it keeps on disk (``grader.reference``), both
written by one warm-up run into a cache folder of this run's own.  A second
row per lab shows the first grade after installing: no bytecode of the
project's own modules (their ``__pycache__`` removed before each run and
``PYTHONDONTWRITEBYTECODE=1``, as this machine's shell sets it; the
libraries keep theirs, which pip writes at install) and ``GRADER_CACHE=off``.
Standalone: ``.venv/bin/python bench/grader_bench.py [--quick]``.
"""

from __future__ import annotations

import ast
import csv
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(HERE), str(ROOT)]

from common import Row, fmt_seconds  # noqa: E402

from course.labs import LABS, Lab  # noqa: E402

PY = sys.executable
COLD_GOAL = 1.0            # seconds, a single cold grade (issue 9)
BATCH_GOAL = 5.0           # batch throughput, as a multiple of nbgrader's
#: appended to the reference's __init__.py: a typical partly-wrong submission
PARTLY = {
    "nis_lab": "\n\n_right_nis = nis\n\n\ndef nis(y, S):\n    return _right_nis(y, S) * 1.01\n",
    "wls_lab": "\n\n_right_wls = wls\n\n\ndef wls(H, z, R=None, x0=None, P0=None):\n"
               "    x, P = _right_wls(H, z, R, x0, P0)\n    return x * 1.01, P\n",
    "irls_lab": "\n\n_right_mad = mad_sigma\n\n\ndef mad_sigma(r):\n"
                "    return _right_mad(r) * 1.01\n",
}


_CACHE = Path(tempfile.gettempdir()) / f"grader-bench-cache-{os.getpid()}"   # made on first use


def _env(cached: bool = True) -> dict[str, str]:
    """The environment of the grader's runs: with its caches (this run's own), or none."""
    env = dict(os.environ, PATH=str(Path(PY).parent) + os.pathsep + os.environ.get("PATH", ""))
    if cached:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["GRADER_CACHE"] = str(_CACHE)
    else:
        env.update(PYTHONDONTWRITEBYTECODE="1", GRADER_CACHE="off")
    return env


def make_submissions(lab: Lab, n: int, where: Path) -> Path:
    """``n`` copies of the reference and ``n`` of the partly-wrong submission."""
    subs = where / "submissions"
    for kind in ("ref", "partly"):
        for i in range(n):
            d = subs / f"{kind}{i:03d}" / lab.name
            shutil.copytree(lab.package_dir, d, ignore=shutil.ignore_patterns("__pycache__"))
            if kind == "partly":
                (d / "__init__.py").write_text((d / "__init__.py").read_text() + PARTLY[lab.name])
    return subs


def _run(args: list[str], env: dict[str, str]) -> float:
    t = time.perf_counter()
    r = subprocess.run([PY, "-m", "grader", *args], cwd=ROOT, capture_output=True, text=True,
                       env=env)
    if r.returncode != 0:
        raise SystemExit(f"grader {args[0]} failed:\n{r.stderr[-3000:]}")
    return time.perf_counter() - t


OWN_CODE = ("grader", "course", "labsolutions", "labs")


def _forget_bytecode() -> None:
    for top in OWN_CODE:
        for d in (ROOT / top).rglob("__pycache__"):
            shutil.rmtree(d, ignore_errors=True)


def bench_cold(lab: Lab, subs: Path, k: int, cached: bool = True) -> list[float]:
    """Wall seconds of ``k`` cold ``grade`` runs: after one warm-up that writes the caches,
    or (``cached=False``) each with none of them."""
    every = sorted(subs.iterdir())                    # partly*, then ref*: take both kinds
    picked = [every[i * len(every) // k] for i in range(k)]
    out = subs.parent / ("cold" if cached else "first")
    if cached:
        _run(["grade", "--lab", lab.name, "--submission", str(picked[0]), "--out",
              str(out / "w")], _env())
    times = []
    for i, s in enumerate(picked):
        if not cached:
            _forget_bytecode()
        times.append(_run(["grade", "--lab", lab.name, "--submission", str(s), "--out",
                           str(out / f"{i}")], _env(cached)))
    return times


def bench_batch(lab: Lab, subs: Path, jobs: int = 2) -> tuple[float, int]:
    """(wall seconds, submissions) of one ``batch --jobs`` over every submission."""
    out = subs.parent / f"batch{jobs}"
    wall = _run(["batch", "--lab", lab.name, str(subs), "--out", str(out), "--jobs", str(jobs),
                 "--no-progress"], _env())
    with open(out / "scores.csv") as f:
        return wall, sum(1 for _ in csv.DictReader(f))


# --------------------------------------------------------------------------
# nbgrader: the same package and the lab's public checks as a notebook assignment
# --------------------------------------------------------------------------

def _public_checks(lab: Lab) -> list[tuple[str, str]]:
    """(name, cell source) per public check: the module's imports and constants, the
    function, a call to it."""
    src = (lab.public_tests_dir / f"test_{lab.name}_checks.py").read_text()
    tree = ast.parse(src)
    lines = src.splitlines(keepends=True)
    header = "".join("".join(lines[n.lineno - 1:n.end_lineno]) for n in tree.body
                     if isinstance(n, (ast.Import, ast.ImportFrom, ast.Assign)))
    return [(n.name, header + "".join(lines[n.lineno - 1 - len(n.decorator_list):n.end_lineno])
             + f"\n{n.name}()\n")
            for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")]


def _solution_cell(lab: Lab, pkg: Path) -> str:
    """The package, written out beside the notebook and imported: the student's code cell
    (one nbgrader solution region; the package's own region markers, comments, dropped)."""
    marks = ("### BEGIN SOLUTION", "### END SOLUTION")
    files = {p.relative_to(pkg).as_posix():
             "".join(ln for ln in p.read_text().splitlines(keepends=True)
                     if ln.strip() not in marks)
             for p in sorted(pkg.rglob("*.py")) if "__pycache__" not in p.parts}
    return ("### BEGIN SOLUTION\n"
            "import pathlib, sys\n"
            f"_files = {files!r}\n"
            "for _rel, _text in _files.items():\n"
            f"    _p = pathlib.Path({lab.name!r}) / _rel\n"
            "    _p.parent.mkdir(parents=True, exist_ok=True)\n"
            "    _p.write_text(_text)\n"
            "sys.path.insert(0, '.')\n"
            f"from {lab.name} import *\n"
            "### END SOLUTION\n")


def _notebook(code: str, checks: list[tuple[str, str]]):
    import nbformat
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    cell = nbformat.v4.new_code_cell(code)
    cell.metadata["nbgrader"] = {"grade": False, "grade_id": "solution", "locked": False,
                                 "schema_version": 3, "solution": True, "task": False}
    nb.cells.append(cell)
    for name, src in checks:
        c = nbformat.v4.new_code_cell(src)
        c.metadata["nbgrader"] = {"grade": True, "grade_id": name, "locked": True, "points": 1,
                                  "schema_version": 3, "solution": False, "task": False}
        nb.cells.append(c)
    return nb


def bench_nbgrader(lab: Lab, subs: Path, n: int) -> tuple[float, int]:
    """(wall seconds, notebooks) of one ``nbgrader autograde`` of ``n`` submissions."""
    import nbformat
    course = subs.parent / f"nbgrader-{lab.name}"
    (course / "source" / lab.name).mkdir(parents=True)
    checks = _public_checks(lab)
    nbformat.write(_notebook(_solution_cell(lab, lab.package_dir), checks),
                   course / "source" / lab.name / f"{lab.name}.ipynb")
    (course / "nbgrader_config.py").write_text(
        "c = get_config()\n"
        f"c.CourseDirectory.root = {str(course)!r}\n"
        f"c.CourseDirectory.db_url = 'sqlite:///{course}/gradebook.db'\n"
        "c.CourseDirectory.course_id = 'bench'\n"
        "c.ExecutePreprocessor.timeout = 60\n")
    nbg = [PY, "-m", "nbgrader"]
    r = subprocess.run(nbg + ["generate_assignment", lab.name, "--force"], cwd=course,
                       env=_env(), capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"nbgrader generate_assignment failed:\n{r.stdout}\n{r.stderr}")
    release = course / "release" / lab.name / f"{lab.name}.ipynb"
    every = sorted(subs.iterdir())
    picked = [p for p in every if p.name.startswith("ref")][: n - n // 2] + \
             [p for p in every if p.name.startswith("partly")][: n // 2]
    for sub in picked:
        nb = nbformat.read(release, as_version=4)
        nb.cells[0].source = _solution_cell(lab, sub / lab.name)
        d = course / "submitted" / sub.name / lab.name
        d.mkdir(parents=True)
        nbformat.write(nb, d / f"{lab.name}.ipynb")
        (d / "timestamp.txt").write_text("2026-09-30 12:00:00 UTC")
    t = time.perf_counter()
    r = subprocess.run(nbg + ["autograde", lab.name, "--force"], cwd=course, env=_env(),
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"nbgrader autograde failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return wall, len(picked)


def rows(quick: bool = False) -> list[Row]:
    """Cold grade per lab (cached, and nothing cached) and batch throughput, each against
    nbgrader in this run."""
    k, nb_n, batch_n = (3, 2, 6) if quick else (7, 10, 20)
    out: list[Row] = []
    where = Path(tempfile.mkdtemp(prefix="grader-bench-"))
    try:
        nb_per: dict[str, float] = {}
        for lab in LABS:
            subs = make_submissions(lab, max(k, nb_n, batch_n if lab.name == "nis_lab" else 0),
                                    where / lab.name)
            cold = statistics.median(bench_cold(lab, subs, k))
            first = statistics.median(bench_cold(lab, subs, k, cached=False))
            wall, count = bench_nbgrader(lab, subs, nb_n)
            nb_per[lab.name] = nb = wall / count
            out.append(Row(f"cold `grade`, {lab.name} (median of {k})", fmt_seconds(cold),
                           f"<= {COLD_GOAL:g} s", f"nbgrader autograde: {fmt_seconds(nb)} per "
                           f"notebook ({nb / cold:.1f}x slower)", cold <= COLD_GOAL))
            out.append(Row(f"cold `grade`, {lab.name}, nothing cached", fmt_seconds(first), "-",
                           f"with the caches: {fmt_seconds(cold)}", None))
            if lab.name == "nis_lab":
                wall, count = bench_batch(lab, subs)
                per = wall / count
                ratio = nb / per
                out.append(Row(f"`batch --jobs 2`, {count} nis_lab submissions",
                               f"{fmt_seconds(per)} per submission ({ratio:.1f}x nbgrader)",
                               f">= {BATCH_GOAL:g}x nbgrader's throughput",
                               f"nbgrader autograde: {fmt_seconds(nb)} per notebook",
                               ratio >= BATCH_GOAL))
    finally:
        shutil.rmtree(where, ignore_errors=True)
        shutil.rmtree(_CACHE, ignore_errors=True)
    return out


if __name__ == "__main__":
    from run import table
    print(table([("grader", r) for r in rows(quick="--quick" in sys.argv)]))
