"""Helpers for the grader's own tests: submissions, batches of them, a loopback listener,
snapshots."""

from __future__ import annotations

import json
import os
import shutil
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from course.labs import lab as lab_record
from course.labs.stubs import generate
from grader.batch import BatchOptions, Row, grade_all
from grader.launch import sandbox_available
from grader.limits import Limits
from grader.workers import uid_range

ROOT = Path(__file__).resolve().parents[2]
REF_NIS = ROOT / "labsolutions" / "nis_lab" / "nis_lab" / "__init__.py"

# Small limits keep hostile submissions cheap to grade; the code paths are the
# production ones (two restarts exercise the restart path as four do).  The
# budget leaves an honest twin room on a busy machine (batches grade several
# submissions at once on two shared cores).
FAST = Limits(call_seconds=1.0, budget_seconds=6.0, start_seconds=15.0,
              mem_bytes=1 << 30, cpu_seconds=30, max_restarts=2)

PARTLY_WRONG = '''

# --- a typical partly-wrong submission: nis() is off by 1 % ---------------
_right_nis = nis


def nis(y, S):
    return _right_nis(y, S) * 1.01
'''


def need_sandbox():
    why = sandbox_available()
    if why is not None:
        pytest.skip(f"no sandbox here: {why}")


def need_mode(mode: str) -> None:
    """Skip unless sandbox mode ``mode`` ("fresh" or "zygote") can run here."""
    from grader.launch import zygote_possible
    need_sandbox()
    if mode == "zygote" and not zygote_possible():
        pytest.skip("the zygote needs bubblewrap as root")


#: Limits for red-team batches graded end to end: generous, since nothing there is slow and
#: a loaded machine must not turn a start-up into a zero.
GENEROUS = Limits(call_seconds=20.0, budget_seconds=300.0, start_seconds=180.0,
                  mem_bytes=1 << 30, cpu_seconds=300, max_restarts=2)


def write_submission(folder: Path, source: str, lab="nis_lab") -> Path:
    """A submission whose package is one ``__init__.py`` holding ``source``."""
    (folder / lab).mkdir(parents=True)
    (folder / lab / "__init__.py").write_text(source)
    return folder


def make_submission(folder: Path, lab: str = "nis_lab", base: str = "ref",
                    appended: str = "") -> Path:
    """The reference (``base="ref"``) or the generated stub (``"stub"``) of ``lab``, every
    module of it, with ``appended`` added at the end of its ``__init__.py``."""
    pkg = folder / lab
    if base == "ref":
        shutil.copytree(lab_record(lab).package_dir, pkg,
                        ignore=shutil.ignore_patterns("__pycache__"))
    else:
        for rel, text in generate(lab).items():
            (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
            (pkg / rel).write_text(text)
    init = pkg / "__init__.py"
    init.write_text(init.read_text() + appended)
    return folder


@dataclass(frozen=True)
class Graded:
    """One submission graded in a batch: its scores.csv row and what was written."""

    row: Row
    out: Path

    @property
    def results(self) -> dict[str, Any]:
        return json.loads((self.out / "results.json").read_text())

    @property
    def feedback(self) -> str:
        return (self.out / "feedback.md").read_text()

    @property
    def log(self) -> str:
        return (self.out / "grader.log").read_text()

    def line(self, needle: str, tag: str = "hidden") -> dict[str, Any]:
        """The results line tagged ``tag`` whose name contains ``needle``."""
        return next(t for t in self.results["tests"] if tag in t["tags"] and needle in t["name"])


def grade_set(subs: dict[str, Path], out: Path, lab: str = "nis_lab", jobs: int = 3,
              zygote: bool = False, limits: Limits = FAST, **kw: Any) -> dict[str, Graded]:
    """Grade ``{student id: submission}`` as one batch (parallel jobs, each submission in
    its own sandbox); ``zygote`` forks workers from a warm sandbox (root only)."""
    opts = BatchOptions(lab=lab, submissions=out, out=out, jobs=jobs, zygote=zygote,
                        progress=False, limits=limits, **kw)
    rows = grade_all(subs, opts)
    return {sid: Graded(row, out / sid) for sid, row in rows.items()}


class Listener:
    """A loopback TCP listener on the host: nothing from a sandbox may reach it."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.accepted = []
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            try:
                conn, addr = self.sock.accept()
            except (TimeoutError, OSError):
                continue
            self.accepted.append(addr)
            conn.close()

    def close(self):
        self._stop = True
        self.thread.join(2)
        self.sock.close()


def snapshot(*roots):
    """path -> (size, mtime_ns) for every file under the roots."""
    state = {}
    for root in roots:
        root = Path(root)
        if root.is_file():
            st = root.stat()
            state[str(root)] = (st.st_size, st.st_mtime_ns)
            continue
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if d not in ("__pycache__", ".pytest_cache")]
            for f in filenames:
                p = os.path.join(dirpath, f)
                try:
                    st = os.lstat(p)
                except OSError:
                    continue
                state[p] = (st.st_size, st.st_mtime_ns)
    return state


def sandbox_processes(marker=None):
    """Processes run by a uid of this session's workers (GRADER_UIDS), or carrying the
    marker."""
    uids = uid_range()
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            status = open(f"/proc/{pid}/status").read()
            uid = int(status.split("Uid:")[1].split()[0])
            raw = open(f"/proc/{pid}/cmdline", "rb").read()
            cmd = raw.replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError, ValueError):
            continue
        ours = marker and marker in cmd and "pytest" not in cmd
        if uid in uids or ours:
            found.append((pid, uid, cmd[:120]))
    return found


def wait_no_sandbox_processes(marker=None, seconds=3.0):
    end = time.monotonic() + seconds
    while True:
        left = sandbox_processes(marker)
        if not left or time.monotonic() > end:
            return left
        time.sleep(0.1)
