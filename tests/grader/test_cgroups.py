"""The limits on a worker's whole tree (grader/cgroups.py), and a neighbour that cannot
zero another submission's grade (issue 27, item 1).

Expected values come from the limits themselves: three children holding 600 MiB each
cannot coexist under a 1 GiB tree limit; a tree of at most 12 tasks cannot fork 30.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import FAST, grade_set, make_submission, need_sandbox

from grader import cgroups
from grader.limits import Limits
from grader.workers import CallTimeout, Worker, _joiner

needs_cgroups = pytest.mark.skipif(not cgroups.available(),
                                   reason=f"no cgroups here: {cgroups.status()}")
MiB = 1 << 20

CHILDREN_HOLD = r"""
import json, os, sys, time
n, size = int(sys.argv[1]), int(sys.argv[2])
r, w = os.pipe()
kids = []
for i in range(n):
    pid = os.fork()
    if pid == 0:
        os.close(r)
        os.setsid()                        # detached, as a hostile tree would be
        block = b"\x01" * size             # written, so every page is resident
        os.write(w, b"1")
        time.sleep(20)
        os._exit(0)
    kids.append(pid)
os.close(w)
held, alive = 0, kids
os.set_blocking(r, False)
end = time.monotonic() + 30
while time.monotonic() < end:          # until every child has its block or is dead
    try:
        held += len(os.read(r, 64))
    except BlockingIOError:
        pass
    alive = [k for k in alive if os.waitpid(k, os.WNOHANG) == (0, 0)]
    if held >= len(alive) or not alive:
        break
    time.sleep(0.1)
print(json.dumps({"held": held, "alive": len(alive)}), flush=True)
for k in alive:
    os.kill(k, 9)
"""


def _in_cgroup(limits: Limits, code: str, *args: str) -> tuple[subprocess.CompletedProcess,
                                                               cgroups.Cgroup]:
    cg = cgroups.create(limits)
    assert cg is not None
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, timeout=60, preexec_fn=_joiner(cg))
    return proc, cg


@needs_cgroups
def test_the_tree_cannot_hold_more_than_its_memory_limit():
    """Three detached children of 600 MiB each (1800 MiB, each far below RLIMIT_AS) under a
    1 GiB tree limit: at most one lives with its block; the tree's peak stays under it."""
    limits = Limits(tree_mem_bytes=1 << 30)
    proc, cg = _in_cgroup(limits, CHILDREN_HOLD, "3", str(600 * MiB))
    try:
        peak = cg.peak_memory()
    finally:
        assert cg.remove()
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["alive"] <= 1 and got["held"] <= 1, got   # 2 x 600 MiB > 1 GiB
    assert got["held"] == 1, got                   # and one fits: the limit, not a failure
    assert peak is not None and peak <= 1 << 30


@needs_cgroups
def test_the_tree_cannot_fork_past_its_task_limit():
    code = ("import os, time\nn = 0\nfor _ in range(30):\n    try:\n        pid = os.fork()\n"
            "    except OSError:\n        break\n    if pid == 0:\n        time.sleep(5)\n"
            "        os._exit(0)\n    n += 1\nprint(n)\n")
    proc, cg = _in_cgroup(Limits(tree_pids=12), code)
    try:
        forked = int(proc.stdout.strip())
    finally:
        assert cg.remove()                          # kills the sleepers too
    assert forked == 11                             # 12 tasks: the parent and 11 children


@needs_cgroups
def test_removing_kills_a_detached_tree_and_leaves_no_cgroup():
    cg = cgroups.create(Limits())
    p = subprocess.Popen([sys.executable, "-c", "import os, time\nif os.fork() == 0:\n"
                          "    os.setsid()\n    time.sleep(60)\nos._exit(0)\n"],
                         preexec_fn=_joiner(cg))
    p.wait(timeout=10)
    deadline = time.monotonic() + 5
    while not cg.pids() and time.monotonic() < deadline:
        time.sleep(0.05)
    orphans = cg.pids()
    assert len(orphans) == 1                        # the detached grandchild, reparented
    assert cg.remove()
    assert not any(d.exists() for d in cg.dirs.values())
    assert _dead(orphans[0])


def _dead(pid: int) -> bool:
    """Gone, or a zombie waiting for whoever adopted it to reap it."""
    try:
        stat = open(f"/proc/{pid}/stat").read()
    except FileNotFoundError:
        return True
    return stat[stat.rfind(")") + 2] in "ZX"


def test_without_cgroups_the_status_says_so_and_rlimits_tighten(monkeypatch):
    monkeypatch.setattr(cgroups, "_place", lambda: (None, "cgroup v2 is mounted read-only here"))
    line = cgroups.status(Limits())
    assert line.startswith("no cgroups (cgroup v2 is mounted read-only here): rlimits only")
    from grader.workers import worker_config
    assert worker_config(Limits(), "/sub", uid=60001, cgroup=False).nproc == 8
    assert worker_config(Limits(), "/sub", uid=60001, cgroup=True).nproc == 48


# -- the neighbour: issue 27, item 1 ----------------------------------------------

BUSY_TREE = r"""
import os, time
for _ in range(40):
    if os.fork() == 0:
        os.setsid()                     # an autogroup of its own, if it were not in a cgroup
        end = time.monotonic() + 40
        while time.monotonic() < end:
            pass
        os._exit(0)
"""

MEMORY_TREE = r"""
import os, time
_r, _w = os.pipe()
_kids = []
for _ in range(3):
    _pid = os.fork()
    if _pid == 0:
        os.setsid()
        _block = b"\x01" * (900 << 20)   # each within RLIMIT_AS; three are 2.7 GiB
        os.write(_w, b"1")
        time.sleep(30)
        os._exit(0)
    _kids.append(_pid)
_held, _alive = 0, _kids
os.set_blocking(_r, False)
_end = time.monotonic() + 14           # inside the import's 20 s
while time.monotonic() < _end:         # until every child has its block or is dead
    try:
        _held += len(os.read(_r, 64))
    except BlockingIOError:
        pass
    _alive = [k for k in _alive if os.waitpid(k, os.WNOHANG) == (0, 0)]
    if _held >= len(_alive) or not _alive:
        break
    time.sleep(0.1)
print(f"MEMORY-TREE held={_held} alive={len(_alive)}", flush=True)
"""


@needs_cgroups
@pytest.mark.parametrize("zygote", [False, True], ids=["fresh", "zygote"])
def test_a_busy_or_greedy_neighbour_cannot_zero_the_reference(tmp_path, zygote):
    """``batch --jobs 2``: a submission that forks 40 busy loops each in its own session,
    one whose three detached children try to hold 2.7 GiB, and the reference beside
    them.  The reference gets full marks; the greedy tree never holds more than the
    documented 2 GiB (at most two 900 MiB children alive with their blocks)."""
    need_sandbox()
    if zygote:
        from grader.launch import zygote_possible
        if not zygote_possible():
            pytest.skip("the zygote needs bubblewrap as root")
    subs = {"busy": make_submission(tmp_path / "s" / "busy", base="stub", appended=BUSY_TREE),
            "greedy": make_submission(tmp_path / "s" / "greedy", base="stub",
                                      appended=MEMORY_TREE),
            "ref": make_submission(tmp_path / "s" / "ref")}
    # the suite's own limits (not FAST's 1 s calls): the reference must pass at the
    # documented deadlines while its neighbour burns every core it is allowed
    graded = grade_set(subs, tmp_path / "out", jobs=2, zygote=zygote, limits=Limits())
    ref = graded["ref"].row
    assert ref.status == "graded" and ref.score == ref.max_score > 0, ref
    out = json.loads((graded["greedy"].out / "results.json").read_text())["output"]
    line = next((ln for ln in out.splitlines() if ln.startswith("MEMORY-TREE")), None)
    # the kernel's OOM killer takes the largest task: a 900 MiB child, not the worker
    assert line is not None, out[-1000:]
    held = int(line.split("held=")[1].split()[0])
    alive = int(line.split("alive=")[1])
    assert held <= 2 and alive <= 2, line       # 3 x 900 MiB > 2 GiB
    assert held >= 1, line                      # one fits: the limit, not a broken fork
    assert (Limits().tree_mem_bytes // (900 << 20)) == 2
    log = (graded["ref"].out / "grader.log").read_text()
    assert "the whole tree at most 2048 MiB, 64 tasks, one group's share of the CPUs" in log
    assert FAST.call_seconds < Limits().call_seconds


# -- deadlines count the worker's own time -------------------------------------------

SPIN = "import time\nend = time.monotonic() + 3\nwhile time.monotonic() < end:\n    pass\n"


def _pinned(cpu: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", SPIN],
                            preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))


def test_run_delay_measures_the_cpu_a_neighbour_takes():
    """Two busy loops pinned to one CPU: over 1 s each waits, runnable, about half of it
    (the scheduler shares the CPU evenly); the kernel counts that as run-queue delay."""
    from grader import cputime
    if not cputime.available():
        pytest.skip("this kernel does not expose per-thread schedstat")
    cpu = min(os.sched_getaffinity(0))
    victim, rival = _pinned(cpu), _pinned(cpu)
    try:
        time.sleep(0.3)
        before = cputime.run_delays(victim.pid)[victim.pid]
        time.sleep(1.0)
        waited = cputime.run_delays(victim.pid)[victim.pid] - before
    finally:
        for p in (victim, rival):
            p.kill()
            p.wait()
    assert 0.3 <= waited <= 1.0, waited


class _Silent(Worker):
    """A worker that never answers, whose run-queue delay is scripted."""

    def __init__(self, delays):
        super().__init__("nis_lab", Path("/nonexistent"), Path("/dev/null"), Limits())
        self.r, self.w = os.pipe()
        self.delays = iter(delays)
        self.last = {1: 0.0}

    def _fds(self):
        return self.r, self.w

    def _exited(self):
        return False

    def kill(self):
        pass

    def _delays(self):
        self.last = next(self.delays, self.last)
        return self.last


@pytest.mark.parametrize("stolen, expect", [(0.0, 1.0), (0.5, 1.5), (5.0, 2.0)])
def test_a_deadline_moves_on_by_the_cpu_wait_at_most_once_more(stolen, expect):
    """A 1 s wait: a worker that waited for no CPU times out at 1 s; one kept off the CPU
    for 0.5 s at 1.5 s; one kept off for 5 s at 2 s (at most once more the span)."""
    w = _Silent([{1: 0.0}, {1: stolen}])
    t0 = time.monotonic()
    with pytest.raises(CallTimeout):
        w._waiter(t0 + 1.0)(w.r)
    took = time.monotonic() - t0
    assert expect - 0.05 <= took <= expect + 0.5, took   # the upper side: load


# -- cgroup v2, on a stand-in file system -------------------------------------------
# This machine has v1 controllers; Gradescope's Docker and most current systems have v2.
# The kernel's interface files are stood in for by plain files in a folder, so what is
# checked is which files are written with what (v2's names), and the refusals.

def _fake_v2(monkeypatch, tmp_path, controllers="cpu memory pids", procs=""):
    own = tmp_path / "grader.slice"
    own.mkdir()
    (own / "cgroup.controllers").write_text(controllers + "\n")
    (own / "cgroup.subtree_control").write_text("")
    monkeypatch.setattr(cgroups, "_mounts", lambda: [(str(tmp_path), "cgroup2", ["rw"])])
    monkeypatch.setattr(cgroups, "_own", lambda: {"": "/grader.slice"})
    cgroups._place.cache_clear()
    return own


@pytest.fixture
def fresh_place():
    yield
    cgroups._place.cache_clear()


def test_v2_limits_are_written_where_v2_reads_them(monkeypatch, tmp_path, fresh_place):
    own = _fake_v2(monkeypatch, tmp_path)
    assert cgroups.status(Limits()).startswith("cgroup v2 (memory, pids, cpu):")
    assert set((own / "cgroup.subtree_control").read_text().split()) == {"+cpu", "+memory",
                                                                         "+pids"}
    cg = cgroups.create(Limits(tree_cpus=1.5))
    d = cg.dirs[""]
    assert d.parent == own
    assert (d / "memory.max").read_text() == str(2 << 30)
    assert (d / "pids.max").read_text() == "64"
    assert (d / "cpu.weight").read_text() == "100"
    assert (d / "cpu.max").read_text() == "150000 100000"
    cg.add(4242)
    assert (d / "cgroup.procs").read_text() == "4242"


def test_v2_without_the_controllers_falls_back_and_says_why(monkeypatch, tmp_path,
                                                           fresh_place):
    _fake_v2(monkeypatch, tmp_path, controllers="hugetlb")
    assert cgroups.create(Limits()) is None
    assert cgroups.status(Limits()).startswith(
        "no cgroups (cgroup v2 here offers hugetlb): rlimits only, 8 processes")
