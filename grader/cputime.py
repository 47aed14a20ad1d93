"""CPU time of a sandbox's processes, read from the host's ``/proc``.

The complexity tests compare the cost of a student's function at two sizes.
Wall time on a shared machine is what else the machine does as much as what
the function does: on the 2-core grading machine an honest ``rolling_nis``
and a loop over its windows overlapped under load.  The CPU time the
worker's processes were given is nearly blind to that load, and it is counted
by the kernel, outside the sandbox, where the submission cannot touch it:
``/proc/<pid>/task/<tid>/schedstat`` (nanoseconds on the CPU, every thread)
plus ``cutime``/``cstime`` of ``/proc/<pid>/stat`` (children already reaped,
in clock ticks), summed over the process and all its descendants.

Reading it needs ``/proc/<pid>/task/<tid>/children`` (Linux 3.5+,
``CONFIG_PROC_CHILDREN``); where that is missing :func:`available` is false
and callers time with the wall clock, as before.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["available", "subtree", "tree_cpu_seconds", "host_pid"]

PROC = Path("/proc")
TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def available() -> bool:
    """Whether this kernel exposes what :func:`tree_cpu_seconds` reads."""
    me = os.getpid()
    return (PROC / str(me) / "task" / str(me) / "children").exists() and \
        (PROC / str(me) / "task" / str(me) / "schedstat").exists()


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return ""                    # exited between listing and reading: nothing to add


def _tasks(pid: int) -> list[str]:
    try:
        return os.listdir(PROC / str(pid) / "task")
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return []


def subtree(pid: int) -> list[int]:
    """``pid`` and every live descendant (every thread's children)."""
    seen, todo = [], [pid]
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.append(p)
        for tid in _tasks(p):
            todo.extend(int(c) for c in _read(PROC / str(p) / "task" / tid / "children").split())
    return seen


def tree_cpu_seconds(pid: int) -> float:
    """CPU seconds used so far by ``pid`` and its live descendants, every thread counted
    (exited ones too), plus the children they have already reaped.

    A child that has exited and is not yet reaped is counted while the kernel
    still lists it among its parent's children (a zombie); what no reading
    can see is less than a tick per live thread of exited threads' time."""
    return sum(_process_cpu(p) for p in subtree(pid))


def _stat_ticks(path: Path) -> tuple[int, int]:
    """(utime + stime, cutime + cstime) of a ``stat`` file, in clock ticks."""
    stat = _read(path)
    fields = stat[stat.rfind(")") + 2:].split()   # the name may hold spaces and ')'
    if len(fields) < 15:
        return 0, 0
    return int(fields[11]) + int(fields[12]), int(fields[13]) + int(fields[14])


def _process_cpu(pid: int) -> float:
    """CPU seconds of one process: its live threads to the nanosecond, plus its exited
    threads and reaped children in clock ticks.

    The kernel keeps an exited thread's time only in the process's total
    (``/proc/<pid>/stat``, ticks); the part of that total no live thread
    accounts for is the exited threads'.  Each live thread's ticks are
    truncated on their own, so the difference carries up to one tick per
    live thread of rounding: that much is not counted (with no exited
    thread the difference is all rounding, and the clock does not jitter by
    a tick between two readings)."""
    ns, live_ticks, tasks = 0, 0, _tasks(pid)
    for tid in tasks:
        task = PROC / str(pid) / "task" / tid
        first = _read(task / "schedstat").split()[:1]
        ns += int(first[0]) if first else 0
        live_ticks += _stat_ticks(task / "stat")[0]
    total, reaped = _stat_ticks(PROC / str(pid) / "stat")
    exited = max(0, total - live_ticks - max(len(tasks) - 1, 0))
    return ns / 1e9 + (exited + reaped) / TICK


def _nspid(pid: int) -> list[int]:
    for line in _read(PROC / str(pid) / "status").splitlines():
        if line.startswith("NSpid:"):
            return [int(x) for x in line.split()[1:]]
    return []


def host_pid(root: int, inner: int) -> int | None:
    """The host pid of the process under ``root`` known as ``inner`` in the PID
    namespace ``root``'s children live in (a zygote's children: the zygote
    reports their pids as it sees them).  The shallowest match wins: a process
    deeper down may reuse the same small number in a namespace of its own."""
    best: tuple[int, int] | None = None
    for p in subtree(root):
        ids = _nspid(p)
        if len(ids) > 1 and ids[-1] == inner and (best is None or len(ids) < best[0]):
            best = (len(ids), p)
    return best[1] if best else None
