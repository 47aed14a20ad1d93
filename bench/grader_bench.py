"""Benchmark the grader against ``nbgrader autograde`` on the same machine.

Not a test: it prints measured figures.  For one lab (default nis_lab) it makes
N copies of the reference solution and N of a typical partly-wrong submission
(``nis`` off by 1 %), then measures

* ``grade`` run cold, one CLI process per submission (sandboxed; median);
* ``batch --jobs 2`` over all 2N submissions (per-submission wall time), and
  the same batch scaled to 300 submissions (or run on 300: ``--n 150``);
* ``nbgrader autograde`` on an equivalent notebook assignment: the same code
  in a solution cell and the lab's public checks as grade cells,

and prints the ratio.  Usage::

    .venv/bin/python bench/grader_bench.py [--lab nis_lab] [--n 20] [--nb-n 10]
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
PARTLY = {
    "nis_lab": "\n\n_right_nis = nis\n\n\ndef nis(y, S):\n    return _right_nis(y, S) * 1.01\n",
    "wls_lab": "\n\n_right_wls = wls\n\n\ndef wls(H, z, R=None, x0=None, P0=None):\n"
               "    x, P = _right_wls(H, z, R, x0, P0)\n    return x * 1.01, P\n",
    "irls_lab": "",
}


def make_submissions(lab, n, where: Path):
    ref_pkg = ROOT / "labsolutions" / lab / lab
    subs = where / "submissions"
    subs.mkdir(parents=True)
    for kind in ("ref", "partly"):
        for i in range(n):
            d = subs / f"{kind}{i:03d}" / lab
            shutil.copytree(ref_pkg, d, ignore=shutil.ignore_patterns("__pycache__"))
            if kind == "partly":
                init = d / "__init__.py"
                init.write_text(init.read_text() + PARTLY[lab])
    return subs


def bench_cold(lab, subs, k):
    times = []
    for sub in sorted(subs.iterdir())[:: max(1, len(list(subs.iterdir())) // k)][:k]:
        t = time.perf_counter()
        r = subprocess.run([PY, "-m", "grader", "grade", "--lab", lab, "--submission", str(sub),
                            "--out", str(subs.parent / "cold" / sub.name)],
                           cwd=ROOT, capture_output=True, text=True)
        times.append(time.perf_counter() - t)
        if r.returncode != 0:
            raise SystemExit(f"grade failed: {r.stderr}")
    return times


def bench_batch(lab, subs, jobs=2):
    out = subs.parent / f"batch{jobs}"
    t = time.perf_counter()
    r = subprocess.run([PY, "-m", "grader", "batch", "--lab", lab, str(subs), "--out", str(out),
                        "--jobs", str(jobs), "--no-progress"], cwd=ROOT, capture_output=True,
                       text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"batch failed: {r.stderr}")
    import csv
    per = [float(row["seconds"]) for row in csv.DictReader(open(out / "scores.csv"))]
    return wall, per


# --------------------------------------------------------------------------
# nbgrader: the same code and the lab's public checks as a notebook assignment
# --------------------------------------------------------------------------

def _public_checks(lab):
    src = (ROOT / "labs" / lab / "tests" / f"test_{lab}_checks.py").read_text()
    tree = ast.parse(src)
    lines = src.splitlines(keepends=True)
    header = "import numpy as np\nimport pytest\n"
    for node in tree.body:
        if isinstance(node, (ast.Assign,)) and isinstance(node.targets[0], ast.Name):
            header += "".join(lines[node.lineno - 1:node.end_lineno])
    checks = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
            body = "".join(lines[node.lineno - 1 - len(node.decorator_list):node.end_lineno])
            checks.append((node.name, header + body + f"\n{node.name}()\n"))
    return checks


def _notebook(code, checks):
    import nbformat
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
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


def _flatten(lab, pkg: Path):
    """The package as one cell: its modules' code in import order, relative imports dropped."""
    text = (pkg / "__init__.py").read_text()
    if len(list(pkg.glob("*.py"))) > 1:
        raise SystemExit("the nbgrader comparison supports single-module labs (nis_lab, wls_lab)")
    return text


def bench_nbgrader(lab, subs, n):
    import nbformat
    course = subs.parent / "nbgrader-course"
    (course / "source" / lab).mkdir(parents=True)
    checks = _public_checks(lab)
    ref_code = _flatten(lab, ROOT / "labsolutions" / lab / lab)
    nbformat.write(_notebook(ref_code, checks), course / "source" / lab / f"{lab}.ipynb")
    (course / "nbgrader_config.py").write_text(
        "c = get_config()\n"
        f"c.CourseDirectory.root = {str(course)!r}\n"
        f"c.CourseDirectory.db_url = 'sqlite:///{course}/gradebook.db'\n"
        "c.CourseDirectory.course_id = 'bench'\n"
        "c.ExecutePreprocessor.timeout = 60\n")
    env = dict(os.environ, PATH=str(Path(PY).parent) + os.pathsep + os.environ.get("PATH", ""))
    nbg = [PY, "-m", "nbgrader"]
    r = subprocess.run(nbg + ["generate_assignment", lab, "--force"], cwd=course, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"nbgrader generate_assignment failed:\n{r.stdout}\n{r.stderr}")
    release = course / "release" / lab / f"{lab}.ipynb"
    picked = sorted(subs.iterdir())
    picked = [p for p in picked if p.name.startswith("ref")][: n // 2] + \
             [p for p in picked if p.name.startswith("partly")][: n - n // 2]
    for sub in picked:
        nb = nbformat.read(release, as_version=4)
        nb.cells[0].source = _flatten(lab, sub / lab)
        d = course / "submitted" / sub.name / lab
        d.mkdir(parents=True)
        nbformat.write(nb, d / f"{lab}.ipynb")
        (d / "timestamp.txt").write_text("2026-09-30 12:00:00 UTC")
    t = time.perf_counter()
    r = subprocess.run(nbg + ["autograde", lab, "--force"], cwd=course, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"nbgrader autograde failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return wall, len(picked)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lab", default="nis_lab")
    ap.add_argument("--n", type=int, default=20, help="copies of each kind (2n submissions)")
    ap.add_argument("--cold", type=int, default=6, help="cold single-submission runs")
    ap.add_argument("--nb-n", type=int, default=10, help="submissions for nbgrader")
    ap.add_argument("--keep", action="store_true")
    args = ap.parse_args()
    where = Path(tempfile.mkdtemp(prefix="grader-bench-"))
    try:
        subs = make_submissions(args.lab, args.n, where)
        total = 2 * args.n
        print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start")
        cold = bench_cold(args.lab, subs, args.cold)
        print(f"grade (cold CLI, sandboxed): median {statistics.median(cold):.2f} s, "
              f"min {min(cold):.2f} s over {len(cold)} runs")
        wall, per = bench_batch(args.lab, subs, jobs=2)
        print(f"batch --jobs 2: {total} submissions in {wall:.1f} s = {wall / total:.3f} s per "
              f"submission; per-job median {statistics.median(per):.3f} s")
        print(f"  -> 300 submissions at this rate: {300 * wall / total:.0f} s")
        nb_wall, nb_count = bench_nbgrader(args.lab, subs, args.nb_n)
        nb_per = nb_wall / nb_count
        print(f"nbgrader autograde: {nb_count} submissions in {nb_wall:.1f} s = {nb_per:.2f} s "
              "per submission")
        print(f"ratio nbgrader / ours: {nb_per / statistics.median(cold):.1f}x against a cold "
              f"grade, {nb_per / (wall / total):.1f}x against batch --jobs 2 throughput, "
              f"{nb_per / statistics.median(per):.1f}x against one batch job's per-submission "
              "time")
        print(f"load average at end {os.getloadavg()[0]:.2f}")
        summary = {"lab": args.lab, "cold_median_s": statistics.median(cold),
                   "batch_jobs2_per_submission_s": wall / total,
                   "batch_job_median_s": statistics.median(per),
                   "batch_300_projected_s": 300 * wall / total,
                   "nbgrader_per_submission_s": nb_per}
        print(json.dumps(summary))
    finally:
        if args.keep:
            print(f"kept {where}")
        else:
            shutil.rmtree(where, ignore_errors=True)


if __name__ == "__main__":
    main()
