"""A control group per worker: memory, processes and CPU limits on its whole tree.

Per-process limits do not add up to a limit on a submission: ``RLIMIT_AS`` is per
process, so 48 processes (``RLIMIT_NPROC``) may hold 48 times the documented
memory, and 40 busy loops that each call ``setsid()`` get a scheduler autogroup
each and take the machine from a neighbour graded at the same moment.  A cgroup
holds every process a worker starts, however it detaches, and its limits apply
to their sum: ``memory.max`` (v2) / ``memory.limit_in_bytes`` (v1), swap off for
it, ``pids.max``, and the CPU as one scheduling group (``cpu.weight`` / ``cpu.shares``,
optionally a quota, ``cpu.max`` / ``cpu.cfs_quota_us``): the tasks of a cgroup share
that group's one share of a contended CPU, however many they are, and a task in a
cgroup of its own is never put in an autogroup, so ``setsid()`` buys nothing.

Both versions are supported, each where the grader's own cgroup is: a child of
it is made per worker (v2 needs the controllers enabled in the grader's cgroup's
``cgroup.subtree_control``, which the kernel allows only where no process sits
in that cgroup itself; where that fails, v2 is not usable).  Where no cgroup can
be had (a read-only cgroup file system in a container, no controllers), the
worker falls back to the tightest rlimits (:attr:`grader.limits.Limits.
nproc_without_cgroup`) and :func:`status` says so, for grader.log.

The cgroup file system is written directly: the tools that would do it
(cgroup-tools' ``cgcreate``/``cgset``/``cgclassify``/``cgdelete``, or
``systemd-run --scope``) cost a process per step, ``systemd-run`` needs a running
systemd (none runs here, nor in a Docker container), and a zygote's children
must be moved in by pid between their fork and the student's first line, which
is one write.
"""

from __future__ import annotations

import itertools
import os
import signal
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .limits import Limits

__all__ = ["Cgroup", "available", "status", "create"]

_serial = itertools.count()
MOUNTINFO = Path("/proc/self/mountinfo")
V1_CONTROLLERS = ("memory", "pids", "cpu", "cpuacct")


@dataclass(frozen=True)
class Place:
    """Where this process's cgroup is: one folder per hierarchy (v1) or one (v2)."""

    version: int
    dirs: dict[str, Path]        # controller -> this process's cgroup folder ("" for v2)


def _mounts() -> list[tuple[str, str, list[str]]]:
    """(mount point, fs type, super options) of every cgroup mount."""
    out = []
    try:
        lines = MOUNTINFO.read_text().splitlines()
    except OSError:
        return out
    for line in lines:
        left, _, right = line.partition(" - ")
        fields, rest = left.split(), right.split()
        if len(rest) >= 3 and rest[0] in ("cgroup", "cgroup2"):
            out.append((fields[4], rest[0], rest[2].split(",")))
    return out


def _own() -> dict[str, str]:
    """This process's cgroup paths: controller -> path (v2's under key "")."""
    own = {}
    try:
        for line in Path("/proc/self/cgroup").read_text().splitlines():
            _, ctrls, path = line.split(":", 2)
            for c in (ctrls.split(",") if ctrls else [""]):
                own[c] = path
    except (OSError, ValueError):
        pass
    return own


def _writable(d: Path) -> bool:
    return d.is_dir() and os.access(d, os.W_OK)


@lru_cache(maxsize=1)
def _place() -> tuple[Place | None, str]:
    """Where worker cgroups can be made, and a sentence for grader.log."""
    own = _own()
    mounts = _mounts()
    # v1 first where its controllers are mounted (this machine: memory, pids and cpu are,
    # and the v2 hierarchy beside them has none of them)
    v1 = {}
    for point, fstype, opts in mounts:
        if fstype == "cgroup":
            for c in V1_CONTROLLERS:
                if c in opts and c in own:
                    v1[c] = Path(point) / own[c].lstrip("/")
    if all(c in v1 for c in ("memory", "pids", "cpu")):
        if all(_writable(d) for d in v1.values()):
            return Place(1, v1), "cgroup v1 (memory, pids, cpu" + \
                (", cpuacct)" if "cpuacct" in v1 else ")")
        return None, "cgroup v1 is mounted read-only here"
    for point, fstype, _ in mounts:
        if fstype == "cgroup2" and "" in own:
            d = Path(point) / own[""].lstrip("/")
            try:
                have = set((d / "cgroup.controllers").read_text().split())
            except OSError:
                continue
            need = {"memory", "pids", "cpu"}
            if not need <= have:
                return None, f"cgroup v2 here offers {' '.join(sorted(have)) or 'no controller'}"
            if not _writable(d):
                return None, "cgroup v2 is mounted read-only here"
            try:
                enabled = set((d / "cgroup.subtree_control").read_text().split())
                if not need <= enabled:
                    (d / "cgroup.subtree_control").write_text(
                        " ".join(f"+{c}" for c in sorted(need - enabled)))
            except OSError as exc:
                return None, (f"cgroup v2's controllers cannot be enabled below {d} "
                              f"({exc.strerror})")
            return Place(2, {"": d}), "cgroup v2 (memory, pids, cpu)"
    return None, "no cgroup with memory, pids and cpu controllers here"


def available() -> bool:
    return _place()[0] is not None


def status(limits: Limits | None = None) -> str:
    """One line for grader.log: the tree's limits, or why there are none (and the
    rlimits that stand in)."""
    limits = limits or Limits()
    place, why = _place()
    if place is None:
        return (f"no cgroups ({why}): rlimits only, {limits.nproc_without_cgroup} processes "
                f"of {limits.mem_bytes >> 20} MiB address space each")
    cpu = ("one group's share of the CPUs" if limits.tree_cpus is None
           else f"{limits.tree_cpus:g} CPU")
    return (f"{why}: the whole tree at most {limits.tree_mem_bytes >> 20} MiB, "
            f"{limits.tree_pids} tasks, {cpu}")


class Cgroup:
    """One worker's cgroup (made by :func:`create`); :meth:`add` a pid, :meth:`remove`."""

    def __init__(self, place: Place, limits: Limits) -> None:
        self.version = place.version
        name = f"grader-{os.getpid()}-{next(_serial)}"
        self.dirs = {c: d / name for c, d in place.dirs.items()}
        made = []
        try:
            for d in self.dirs.values():
                d.mkdir()
                made.append(d)
            self._limit(limits)
        except OSError:
            for d in reversed(made):
                try:
                    d.rmdir()
                except OSError:
                    pass
            raise

    def _dir(self, controller: str) -> Path:
        return self.dirs["" if self.version == 2 else controller]

    def _limit(self, limits: Limits) -> None:
        period = 100_000                                   # microseconds
        quota = None if limits.tree_cpus is None else int(limits.tree_cpus * period)
        if self.version == 2:
            d = self.dirs[""]
            (d / "memory.max").write_text(str(limits.tree_mem_bytes))
            if (d / "memory.swap.max").exists():
                (d / "memory.swap.max").write_text("0")
            (d / "pids.max").write_text(str(limits.tree_pids))
            (d / "cpu.weight").write_text("100")            # the default, said once
            if quota is not None:
                (d / "cpu.max").write_text(f"{quota} {period}")
        else:
            m = self.dirs["memory"]
            (m / "memory.limit_in_bytes").write_text(str(limits.tree_mem_bytes))
            if (m / "memory.memsw.limit_in_bytes").exists():   # with swap accounting
                (m / "memory.memsw.limit_in_bytes").write_text(str(limits.tree_mem_bytes))
            (self.dirs["pids"] / "pids.max").write_text(str(limits.tree_pids))
            c = self.dirs["cpu"]
            (c / "cpu.shares").write_text("1024")            # the default, said once
            if quota is not None:
                (c / "cpu.cfs_period_us").write_text(str(period))
                (c / "cpu.cfs_quota_us").write_text(str(quota))

    def add(self, pid: int) -> None:
        """Move ``pid`` (and, as it forks from now on, its children) into this cgroup."""
        for d in self.dirs.values():
            (d / "cgroup.procs").write_text(str(pid))

    def pids(self) -> list[int]:
        found: set[int] = set()
        for d in self.dirs.values():
            try:
                found.update(int(x) for x in (d / "cgroup.procs").read_text().split())
            except (OSError, ValueError):
                pass
        return sorted(found)

    def cpu_seconds(self) -> float | None:
        """CPU time the whole tree has used, dead processes included (None if unknown)."""
        try:
            if self.version == 2:
                for line in (self.dirs[""] / "cpu.stat").read_text().splitlines():
                    if line.startswith("usage_usec "):
                        return int(line.split()[1]) / 1e6
                return None
            if "cpuacct" in self.dirs:
                return int((self.dirs["cpuacct"] / "cpuacct.usage").read_text()) / 1e9
        except (OSError, ValueError):
            pass
        return None

    def peak_memory(self) -> int | None:
        """The most memory the tree held at once, in bytes (None if unknown)."""
        f = (self.dirs[""] / "memory.peak" if self.version == 2
             else self.dirs["memory"] / "memory.max_usage_in_bytes")
        try:
            return int(f.read_text())
        except (OSError, ValueError):
            return None

    def kill(self) -> None:
        """SIGKILL every process in it (v2: ``cgroup.kill`` where the kernel has it)."""
        if self.version == 2 and (self.dirs[""] / "cgroup.kill").exists():
            try:
                (self.dirs[""] / "cgroup.kill").write_text("1")
                return
            except OSError:
                pass
        for _ in range(20):                       # a fork may race the listing: again
            pids = self.pids()
            if not pids:
                return
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass

    def remove(self, wait: float = 5.0) -> bool:
        """Kill what is left, then remove the cgroup (a folder with processes cannot be
        removed: retried until they are gone or ``wait`` seconds pass)."""
        self.kill()
        end = time.monotonic() + wait
        left = list(self.dirs.values())
        while left:
            for d in list(left):
                try:
                    d.rmdir()
                    left.remove(d)
                except FileNotFoundError:
                    left.remove(d)
                except OSError:
                    pass
            if not left or time.monotonic() > end:
                break
            self.kill()
            time.sleep(0.02)
        return not left


def create(limits: Limits) -> Cgroup | None:
    """A new cgroup with ``limits`` for one worker, or None where cgroups cannot be had."""
    place, _ = _place()
    if place is None:
        return None
    try:
        return Cgroup(place, limits)
    except OSError:
        return None
