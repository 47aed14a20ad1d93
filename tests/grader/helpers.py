"""Helpers for the grader's own tests: submissions, a loopback listener, snapshots."""

from __future__ import annotations

import os
import socket
import threading
import time
from pathlib import Path

import pytest

from grader.launch import sandbox_available
from grader.limits import Limits
from grader.workers import UID_BASE, UID_SPAN

ROOT = Path(__file__).resolve().parents[2]
REF_NIS = ROOT / "labsolutions" / "nis_lab" / "nis_lab" / "__init__.py"

# Small limits keep hostile submissions cheap to grade; the code paths are the
# production ones.
FAST = Limits(call_seconds=1.0, budget_seconds=3.0, start_seconds=15.0,
              mem_bytes=1 << 30, cpu_seconds=30)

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


def write_submission(folder: Path, source: str, lab="nis_lab") -> Path:
    (folder / lab).mkdir(parents=True)
    (folder / lab / "__init__.py").write_text(source)
    return folder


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
    """Processes run by a sandbox uid (UID_BASE .. UID_BASE + UID_SPAN - 1), or carrying the
    marker."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            status = open(f"/proc/{pid}/status").read()
            uid = int(status.split("Uid:")[1].split()[0])
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError, ValueError):
            continue
        if UID_BASE <= uid < UID_BASE + UID_SPAN or (marker and marker in cmd and "pytest" not in cmd):
            found.append((pid, uid, cmd[:120]))
    return found


def wait_no_sandbox_processes(marker=None, seconds=3.0):
    end = time.monotonic() + seconds
    while True:
        left = sandbox_processes(marker)
        if not left or time.monotonic() > end:
            return left
        time.sleep(0.1)
