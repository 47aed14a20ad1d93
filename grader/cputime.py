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

import functools
import os
from pathlib import Path

__all__ = ["available", "subtree", "TreeClock", "tree_cpu_seconds", "host_pid", "run_delays"]

PROC = Path("/proc")
TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


@functools.cache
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
    """CPU seconds used so far by ``pid`` and its live descendants (a one-off reading; to
    time something, read a :class:`TreeClock` twice)."""
    return TreeClock(pid)()


class TreeClock:
    """CPU seconds of a process tree: every live thread to the nanosecond, plus the
    exited threads and reaped children of each process, in clock ticks.

    The kernel keeps an exited thread's time only in its process's total
    (``/proc/<pid>/stat``, ticks), so that part is the total less what the
    live threads account for.  Every one of those tick counts is rounded on
    its own: the difference under-counts the exited threads' time by up to
    2 n + 2 ticks with n live threads (never over-counts), and it wobbles
    within that band from one reading to the next as the live threads' counts
    round.  A clock must not wobble (a 10 ms jump between two readings of a
    2 ms call), so the clock keeps, per process, the first value it read and
    moves it only when a reading leaves the band -- which only threads
    exiting since can cause; then it steps up once.  With no exited thread it
    is 0 and the clock is the live threads' nanoseconds alone.

    A child that has exited and is not yet reaped is counted while the kernel
    still lists it among its parent's children (a zombie).

    A thread the clock saw alive and that has exited since is known to the
    nanosecond up to its last reading, so the exited part is the larger of two
    lower bounds: the tick estimate, and the first reading's estimate (threads
    that exited before the clock started) plus the last readings of the threads
    seen to exit since.  Without that, a thread's exit moved its time from the exact
    count to the tick estimate, biased low by up to 2 n + 2 ticks, and the clock
    stepped backwards (28 ms, seen under load).  What is left -- a reaped child's
    time moving into its parent's tick count, rounded down -- can still cost a
    tick, so a reading never returns less than the one before: the clock may
    stall for a tick, never run backwards.
    """

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self._exited: dict[int, int] = {}         # pid -> exited threads' ticks, monotone
        self._live: dict[int, dict[str, int]] = {}    # pid -> {tid: last schedstat ns}
        self._gone: dict[int, int] = {}           # pid -> ns of threads seen alive, exited since
        self._base: dict[int, int] = {}           # pid -> the first reading's exited ticks
        self._last = 0.0

    def __call__(self) -> float:
        total = 0.0
        for p in subtree(self.pid):
            ns, live_ticks, tasks = 0, 0, _tasks(p)
            seen, now = self._live.get(p, {}), {}
            for tid in tasks:
                task = PROC / str(p) / "task" / tid
                first = _read(task / "schedstat").split()[:1]
                now[tid] = int(first[0]) if first else 0
                ns += now[tid]
                live_ticks += _stat_ticks(task / "stat")[0]
            for tid, last in seen.items():         # exited since the last reading (or a
                if now.get(tid, -1) < last:        # reused tid whose count started again)
                    self._gone[p] = self._gone.get(p, 0) + last
            self._live[p] = now
            ticks, reaped = _stat_ticks(PROC / str(p) / "stat")
            # rounding puts the estimate anywhere in a band 2 n + 2 ticks wide below the
            # truth (n live threads): kept at its first value until it leaves that band,
            # which only threads exiting since can make it do
            estimate, band = ticks - live_ticks - 2 * len(tasks) - 1, 2 * len(tasks) + 2
            kept = self._exited.get(p)
            if kept is None or estimate >= kept + band:
                kept = self._exited[p] = max(estimate, kept or 0, 0)
            base = self._base.setdefault(p, kept)
            exited = max(kept / TICK, base / TICK + self._gone.get(p, 0) / 1e9)
            total += ns / 1e9 + exited + reaped / TICK
        self._last = max(self._last, total)
        return self._last


def _stat_ticks(path: Path) -> tuple[int, int]:
    """(utime + stime, cutime + cstime) of a ``stat`` file, in clock ticks."""
    stat = _read(path)
    fields = stat[stat.rfind(")") + 2:].split()   # the name may hold spaces and ')'
    if len(fields) < 15:
        return 0, 0
    return int(fields[11]) + int(fields[12]), int(fields[13]) + int(fields[14])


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


def run_delays(root: int) -> dict[int, float]:
    """Seconds each process of ``root``'s tree has spent runnable but waiting for a CPU
    (the second field of every thread's ``schedstat``, summed per process): the time a
    neighbour -- or the tree itself -- took from it.  Read twice, the difference is what
    a deadline lost to waiting in that span."""
    out = {}
    for p in subtree(root):
        ns = 0
        for tid in _tasks(p):
            fields = _read(PROC / str(p) / "task" / tid / "schedstat").split()
            ns += int(fields[1]) if len(fields) > 1 else 0
        out[p] = ns / 1e9
    return out
