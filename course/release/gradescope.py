"""The Gradescope autograder: ``make autograder LAB=<lab>`` -> ``autograder-<lab>.zip``.

Gradescope unpacks the zip into ``/autograder/source``, runs ``setup.sh`` once
when it builds the image, and ``run_autograder`` for every submission, with the
student's upload in ``/autograder/submission`` and who submitted it in
``/autograder/submission_metadata.json``; it reads ``/autograder/results/results.json``.

``run_autograder`` takes its root from ``AUTOGRADER_ROOT`` (default ``/autograder``)
and its Python from ``AUTOGRADER_PYTHON`` (default the venv ``setup.sh`` made), so
a test can run it end to end against a fake root.  The student id that seeds the
randomised hidden tests comes from the metadata's user ids -- not from the folder
name, which is ``submission`` for everyone.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import NamedTuple

from course.labs import NAMES
from course.paths import ROOT

from .bundle import RELEASE, copy_tracked, write_zip

#: Tracked paths the grading image does not need.
LEFT_OUT = ("book/", "tests/", "bench/", ".ci/", "_config.yml", "_toc.yml")

SETUP_SH = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image (Ubuntu 22.04 or
# 24.04).  It installs only what grading needs: bubblewrap, a Python >= 3.11 and the
# grader's pinned, hashed subset of the course's lock (requirements-grader.lock: NumPy,
# SciPy, pytest and their dependencies; not the book's toolchain), then grades the
# references and the stubs once (selftest), so that every submission starts warm.
# SETUP_NO_APT=1 skips apt-get (the course's own test runs this on a machine that has
# what apt would bring); SETUP_PYTHON names the interpreter to use.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SRC="${{AUTOGRADER_SOURCE:-/autograder/source}}"
cd "$SRC"
if [ -z "${{SETUP_NO_APT:-}}" ]; then
  apt-get update
  apt-get install -y --no-install-recommends bubblewrap ca-certificates python3 python3-venv
fi
new_enough() {{ "$1" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; }}
PY="${{SETUP_PYTHON:-}}"
if [ -z "$PY" ]; then
  # the image's own Python if it is new enough (24.04: 3.12), else 3.11 from the archive
  # (22.04 has it), else one installed by uv (pinned in the lock) under /opt, where every
  # uid can read it (container mode runs the submission as an unprivileged uid)
  for c in python3 python3.13 python3.12 python3.11; do
    if command -v "$c" >/dev/null && new_enough "$(command -v "$c")"; then
      PY="$(command -v "$c")"; break
    fi
  done
fi
if [ -z "$PY" ] && [ -z "${{SETUP_NO_APT:-}}" ]; then
  apt-get install -y --no-install-recommends python3.11 python3.11-venv \\
    && PY="$(command -v python3.11)" || true
fi
if [ -z "$PY" ]; then
  python3 -m venv /opt/uv-bootstrap
  awk '/^uv==/{{p=1}} p{{print; if ($0 !~ /\\\\$/) exit}}' requirements-grader.lock > /opt/uv.lock
  /opt/uv-bootstrap/bin/python -m pip install --quiet --require-hashes --no-deps -r /opt/uv.lock
  UV_PYTHON_INSTALL_DIR=/opt/uv-python /opt/uv-bootstrap/bin/uv python install 3.11
  PY="$(UV_PYTHON_INSTALL_DIR=/opt/uv-python /opt/uv-bootstrap/bin/uv python find 3.11)"
fi
if [ -z "${{SETUP_NO_APT:-}}" ]; then    # Ubuntu ships venv's ensurepip separately
  ver="$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
  case "$PY" in /usr/*) apt-get install -y --no-install-recommends "python$ver-venv" || true;; esac
fi
echo "setup.sh: grading with $PY ($("$PY" --version))"
rm -rf .venv
"$PY" -m venv .venv
awk '/^uv==/{{p=1}} p{{print; if ($0 !~ /\\\\$/) exit}}' requirements-grader.lock > .venv/uv.lock
.venv/bin/python -m pip install --quiet --no-compile --require-hashes --no-deps -r .venv/uv.lock
.venv/bin/uv pip install --quiet --python .venv/bin/python --index-strategy unsafe-best-match \\
  --require-hashes --no-deps -r requirements-grader.lock
.venv/bin/python -m pip install --quiet --no-deps --no-build-isolation -e .
# byte-code once, here: the sandbox imports NumPy and SciPy read-only
.venv/bin/python -m compileall -q -j 0 -x '/tests/' \\
  "$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" >/dev/null
.venv/bin/python -m compileall -q grader course labsolutions >/dev/null
.venv/bin/python -m course.release.gradescope probe   # which sandbox this machine allows
# the references full marks, the stubs zero, in the mode the probe chose (container mode
# needs the source private to root, as run_autograder leaves it)
.venv/bin/python -m course.release.gradescope lock-down --root "$(dirname "$SRC")"
GRADER_SANDBOX="$(.venv/bin/python -m course.release.gradescope probe --mode-only)" \\
  .venv/bin/python -m grader selftest --lab {lab}
"""

#: What grading imports, whose pins (with their dependencies, as the lock's ``# via``
#: comments name them) make requirements-grader.lock: NumPy, SciPy and pytest for the
#: grader, the suites and the references; setuptools and wheel for the editable install
#: of this package; uv to install the rest fast.
GRADER_ROOTS = ("numpy", "scipy", "pytest", "setuptools", "wheel", "uv")


def _entries(lock: str) -> dict[str, tuple[str, set[str]]]:
    """The lock's entries: name -> (its text, the packages that pulled it in)."""
    import re
    out: dict[str, tuple[str, set[str]]] = {}
    blocks = re.split(r"\n(?=[A-Za-z0-9])", lock)
    for block in blocks:
        m = re.match(r"([A-Za-z0-9][A-Za-z0-9._-]*)==", block)
        if not m:
            continue
        name = m.group(1).lower().replace("_", "-")
        via = set()
        for line in block.splitlines():
            t = line.strip().removeprefix("#").strip()
            if t.startswith("via "):
                t = t[4:]
            if line.strip().startswith("#") and t and t != "via" and not t.startswith("-r"):
                via.add(t.lower().replace("_", "-"))
        text = "\n".join(ln for ln in block.splitlines()
                         if not ln.strip().startswith("#")).rstrip()
        out[name] = (text, via)
    return out


def grader_requirements(lock: str, roots: tuple[str, ...] = GRADER_ROOTS,
                        purpose: str = "The grading image's requirements",
                        made_by: str = "`make autograder` (course/release/gradescope.py)"
                        ) -> str:
    """The part of ``lock`` (pip-compile's output, hashes and ``# via`` comments) that
    ``roots`` need: each root and, transitively, every entry pulled in by one of them.
    ``purpose`` and ``made_by`` fill the file's two-line header."""
    entries = _entries(lock)
    missing = [r for r in roots if r not in entries]
    if missing:
        raise ValueError(f"not in the lock: {', '.join(missing)}")
    need = set(roots)
    grew = True
    while grew:
        grew = False
        for name, (_, via) in entries.items():
            if name not in need and via & need:
                need.add(name)
                grew = True
    head = (f"# {purpose}: requirements.lock's pins for "
            + ", ".join(roots) + " and what they pull in.\n"
            f"# Generated by {made_by}; do not edit.\n")
    return head + "\n".join(entries[n][0] for n in sorted(need)) + "\n"


RUN_AUTOGRADER = """\
#!/usr/bin/env bash
# Gradescope runs this for every submission.  Generated by `make autograder LAB={lab}`.
# Whatever happens, results.json is written: by the runner below (a neutral message and
# score 0 when the grader fails, the reason in this script's output, which Gradescope
# shows instructors only), or -- when not even Python starts -- by the trap here.
set -uo pipefail
ROOT="${{AUTOGRADER_ROOT:-/autograder}}"
PY="${{AUTOGRADER_PYTHON:-$ROOT/source/.venv/bin/python}}"
RESULTS="$ROOT/results/results.json"
rm -f "$RESULTS"
last_resort() {{
  if ! [ -s "$RESULTS" ]; then
    mkdir -p "$ROOT/results"
    printf '{{"score": 0.0, "output": "%s", "output_format": "text", "visibility": "visible",'\\
'"stdout_visibility": "hidden", "tests": [], "extra_data": {{"grader_failed": true}}}}\\n' \\
      "{failed}" > "$RESULTS"
    echo "run_autograder: the runner wrote no results.json (Python: $PY); wrote a score of 0"
  fi
}}
trap last_resort EXIT
cd "$ROOT/source" || exit 0
"$PY" -m course.release.gradescope run --lab {lab} --root "$ROOT"
exit 0
"""

#: What a student reads when the grading run itself failed: no verdict on their code, no
#: detail (the reason goes to the instructors-only output).
FAILED_MESSAGE = ("The autograder could not finish grading this submission. This is a "
                  "problem on the grading side, not a verdict on your code; your instructor "
                  "can see the reason and regrade it. Score 0 until then.")
#: How long one grading run may take before the runner gives up on it (Gradescope's own
#: default timeout is longer; every limit of the grader itself is well inside this).
GRADE_TIMEOUT = 900.0


def _valid(results: object) -> bool:
    """A results.json the grader finished: a score and a list of tests."""
    return (isinstance(results, dict) and isinstance(results.get("score"), (int, float))
            and isinstance(results.get("tests"), list))


def failure_results(lab: str, reason: str) -> dict:
    """results.json of a run that could not grade: 0 points, the neutral message for the
    student; the reason is in ``extra_data`` and (printed) in the hidden output."""
    return {"score": 0.0, "output": FAILED_MESSAGE, "output_format": "text",
            "visibility": "visible", "stdout_visibility": "hidden", "tests": [],
            "extra_data": {"lab": lab, "grader_failed": True, "reason": reason[-2000:]}}


def hide_total(results: dict) -> dict:
    """Make sure the total cannot show hidden results early.

    Gradescope withholds a submission's total score from its student while any of its
    tests is not yet visible to them (the instructor guide cites where this is said); the
    runner relies on that only where every hidden test carries its own non-"visible"
    visibility, which it checks here: a hidden test without one is given the lab's
    default, ``after_due_date``.  The run_autograder output stays instructors-only
    (``stdout_visibility``)."""
    for t in results.get("tests", []):
        if "hidden" in t.get("tags", ()) and t.get("visibility") in (None, "visible"):
            t["visibility"] = "after_due_date"
    results["stdout_visibility"] = "hidden"
    return results


def lock_down(root: Path) -> None:
    """Take every other uid's access to what a submission must not read or write.

    In container mode the student's code runs as an unprivileged uid inside this same
    container, so file permissions are the boundary: the results folder, the upload,
    the metadata (names, e-mail addresses) and the source (the grader, its hidden
    suites, the solutions) become root's alone.  The source folder itself stays
    traversable (0711, never listable) for the one thing in it a worker needs, the
    virtual environment's NumPy and SciPy; the grader checks the result as the
    worker's uid before it runs anything (:func:`grader.launch.container_check`)."""
    import stat
    for p in (root / "results", root / "submission", root / "submission_metadata.json"):
        if p.exists() and not p.is_symlink():
            p.chmod(stat.S_IMODE(p.stat().st_mode) & 0o700)
    src = root / "source"
    if src.is_dir():
        src.chmod(0o711)
        for child in src.iterdir():
            if child.name != ".venv" and not child.is_symlink():
                child.chmod(stat.S_IMODE(child.stat().st_mode) & 0o700)


class Mode(NamedTuple):
    """The sandbox a run uses and why (for grader.log and results.json)."""

    name: str               # "bubblewrap" or "container" (grader.launch.MODES)
    why: str


def choose_mode() -> Mode:
    """What this machine allows: bubblewrap if it can create its namespaces, else (as
    root: a platform's container, Gradescope's Docker) container mode.  An explicit
    ``GRADER_SANDBOX`` wins."""
    import os

    from grader.launch import SANDBOX_ENV, Probe
    if os.environ.get(SANDBOX_ENV):
        return Mode(os.environ[SANDBOX_ENV], f"{SANDBOX_ENV} is set")
    why = Probe().reason()
    if why is None:
        return Mode("bubblewrap", "bubblewrap can create its namespaces here")
    if os.geteuid() == 0:
        return Mode("container", f"{why.strip()}; as root in the platform's container, "
                    "each submission runs as a uid of its own")
    return Mode("bubblewrap", f"{why.strip()}; not root, so no container mode either")


def run(lab: str, root: Path, python: str = sys.executable,
        timeout: float = GRADE_TIMEOUT) -> int:
    """Grade ``root/submission`` into ``root/results/results.json``; always write it.

    Everything printed here lands in Gradescope's ``results/stdout``, shown to
    instructors only: the grader's own output, grader.log, and why a run failed."""
    import os
    import subprocess
    out = root / "results"
    out.mkdir(parents=True, exist_ok=True)
    lock_down(root)
    target = out / "results.json"
    reason = None
    try:
        mode = choose_mode()
    except Exception as exc:               # the probe itself broke: say so, grade nothing
        mode, reason = Mode("bubblewrap", "no probe"), f"the sandbox probe failed: {exc!r}"
    print(f"run_autograder: sandbox mode {mode.name} ({mode.why})")
    try:
        sid = student_id(root / "submission_metadata.json")
    except SystemExit as exc:
        sid, reason = None, f"no student id: {exc}"
    if sid is not None and reason is None:
        cmd = [python, "-m", "grader", "grade", "--lab", lab, "--submission",
               str(root / "submission"), "--out", str(out), "--student-id", sid]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                                  stdin=subprocess.DEVNULL,
                                  env={**os.environ, "GRADER_SANDBOX": mode.name})
        except (OSError, subprocess.TimeoutExpired) as exc:
            reason = f"the grader did not finish: {exc}"
        else:
            print(proc.stdout, end="")
            print(proc.stderr, end="")
            if proc.returncode != 0:
                reason = (f"the grader exited with status {proc.returncode}: "
                          f"{proc.stderr.strip()[-1000:]}")
    try:
        results = json.loads(target.read_text())
    except (OSError, ValueError):
        results = None
    if not _valid(results):
        results = failure_results(lab, reason or "the grader wrote no usable results.json")
    else:
        results = hide_total(results)
        if reason is not None:          # graded, but the run failed: every test is at 0
            results.setdefault("extra_data", {})["reason"] = reason
    results.setdefault("extra_data", {})["sandbox_mode"] = f"{mode.name}: {mode.why}"
    tmp = target.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=2, ensure_ascii=False) + "\n")
    tmp.replace(target)
    if reason is not None:
        print(f"run_autograder: grading failed: {reason}")
    log = out / "grader.log"
    if log.is_file():                   # Gradescope keeps results/stdout, not other files
        with log.open("a") as f:
            f.write(f"run_autograder: sandbox mode {mode.name} ({mode.why})\n")
        print("\n" + log.read_text(errors="replace"))
    return 0


def student_id(metadata: Path) -> str:
    """The id that seeds a submission's hidden tests, from Gradescope's metadata.

    The ids of everyone on the submission, sorted and joined by ``+`` (a group
    gets one seed); the submission's own id when no user is listed.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = Path(d) / "m.json"
    ...     _ = p.write_text('{"id": 77, "users": [{"id": 9}, {"id": 4}]}')
    ...     student_id(p)
    '4+9'
    """
    try:
        data = json.loads(Path(metadata).read_text())
    except FileNotFoundError:
        raise SystemExit(f"no submission metadata at {metadata}: is this Gradescope?") from None
    users = sorted(str(u["id"]) for u in data.get("users") or [] if u.get("id") is not None)
    if users:
        return "+".join(users)
    if data.get("id") is not None:
        return f"submission-{data['id']}"
    raise SystemExit(f"{metadata} names no user and no submission id")


class UntrackedFiles(RuntimeError):
    """Files in the grading tree that git does not track: the zip would lack them."""

    def __init__(self, paths: list[str]):
        self.paths = paths
        shown = "\n  ".join(paths[:20]) + ("\n  ..." if len(paths) > 20 else "")
        super().__init__(
            f"{len(paths)} file(s) in the grading source are not tracked by git, so the "
            f"autograder zip would leave them out (a new hidden test would be graded by "
            f"selftest here and be missing on Gradescope):\n  {shown}\n"
            "`git add` them (or delete them, or list them in .gitignore), then run again.")


def untracked(root: Path = ROOT, skip: tuple[str, ...] = LEFT_OUT) -> list[str]:
    """Untracked, not ignored files under ``root`` outside ``skip``, sorted (posix paths)."""
    import subprocess
    out = subprocess.run(["git", "ls-files", "--others", "--exclude-standard", "-z"],
                         cwd=root, capture_output=True, check=True)
    return sorted(p for p in out.stdout.decode().split("\0") if p and not p.startswith(skip))


def build(lab: str, out: Path = RELEASE, root: Path = ROOT) -> Path:
    """Write ``autograder-<lab>.zip`` (setup.sh, run_autograder, the grading source).

    The source is the files git tracks, as they are in the working tree (a modified
    tracked file is packed as modified).  An untracked file in the grading tree raises
    :class:`UntrackedFiles` naming it, and no zip is written: packing only tracked files
    silently dropped a new, not yet added hidden test (issue 26 item 3), and packing
    every untracked file would carry whatever lies around (results, notes) to Gradescope.
    """
    if lab not in NAMES:
        raise ValueError(f"unknown lab {lab!r}; the labs are {', '.join(NAMES)}")
    loose = untracked(root)
    if loose:
        raise UntrackedFiles(loose)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / f"autograder-{lab}"
        copy_tracked(root, folder, skip=LEFT_OUT)
        # Gradescope unpacks the zip into /autograder/source: setup.sh and run_autograder
        # sit at its root, beside the source they use
        for name, text in (("setup.sh", SETUP_SH.format(lab=lab)),
                           ("run_autograder", RUN_AUTOGRADER.format(
                               lab=lab, failed=FAILED_MESSAGE))):
            (folder / name).write_text(text)
            (folder / name).chmod(0o755)
        (folder / "requirements-grader.lock").write_text(
            grader_requirements((root / "requirements.lock").read_text()))
        target = out / f"autograder-{lab}.zip"
        target.unlink(missing_ok=True)
        return write_zip(folder, target, prefix="")


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m course.release.gradescope")
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="write _build/release/autograder-<lab>.zip")
    b.add_argument("--lab", required=True, choices=NAMES)
    s = sub.add_parser("student-id", help="print the seed id from submission_metadata.json")
    s.add_argument("metadata", type=Path)
    r = sub.add_parser("run", help="grade a Gradescope submission; always write results.json")
    r.add_argument("--lab", required=True, choices=NAMES)
    r.add_argument("--root", type=Path, default=Path("/autograder"))
    pr = sub.add_parser("probe", help="print the sandbox mode this machine allows, and why")
    pr.add_argument("--mode-only", action="store_true", help="print the mode's name alone")
    lk = sub.add_parser("lock-down", help="make /autograder's secrets root's alone")
    lk.add_argument("--root", type=Path, default=Path("/autograder"))
    args = ap.parse_args(argv)
    if args.cmd == "probe":
        mode = choose_mode()
        print(mode.name if args.mode_only else f"sandbox mode: {mode.name} ({mode.why})")
        return 0
    if args.cmd == "lock-down":
        lock_down(args.root)
        return 0
    if args.cmd == "run":
        return run(args.lab, args.root)
    if args.cmd == "student-id":
        print(student_id(args.metadata))
        return 0
    try:
        print(build(args.lab))
    except UntrackedFiles as e:
        print(f"autograder: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
