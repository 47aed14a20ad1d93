"""The worker's CPU clock (grader/cputime.py, Student.clock): what the kernel counts for
a process tree, checked against what the processes measured themselves and against
getrusage once they are reaped."""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import replace
from pathlib import Path

import pytest
from helpers import FAST, make_submission

import nis_lab
from course.labs import lab as lab_record
from grader import cputime
from grader.session import Session
from grader.student import Student

pytestmark = pytest.mark.skipif(not cputime.available(), reason="no per-task children in /proc")

# A child that does its work, prints the CPU seconds it measured itself, then waits for
# its stdin to close (so the tree is read while it still lives).
CHILD = textwrap.dedent('''
    import os, sys, threading, time
    def burn(seconds):
        t0 = time.thread_time()
        while time.thread_time() - t0 < seconds:
            pass
    kind = sys.argv[1]
    if kind == "busy":
        burn(0.4)
    elif kind == "sleep":
        time.sleep(0.4)
    elif kind == "thread":
        t = threading.Thread(target=burn, args=(0.3,)); t.start(); burn(0.2); t.join()
    elif kind in ("grandchild", "reaped"):
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            burn(0.3)
            os.write(w, b"x")
            if kind == "grandchild":
                sys.stdin.read()
            os._exit(0)
        os.read(r, 1)                        # the grandchild has burned its 0.3 s
        if kind == "reaped":
            os.waitpid(pid, 0)
    print(time.process_time(), flush=True)
    sys.stdin.read()
''')


def _measure(kind: str) -> tuple[float, float, float]:
    """(the tree's CPU while alive, what the child measured itself, getrusage after)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.Popen([sys.executable, "-c", CHILD, kind], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    own = float(p.stdout.readline())
    tree = cputime.tree_cpu_seconds(p.pid)
    p.stdin.close()
    p.wait(timeout=10)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return tree, own, used


def test_a_busy_process_is_counted_and_a_sleeping_one_is_not():
    tree, own, used = _measure("busy")
    assert own >= 0.4 and tree >= own - 0.02, (tree, own)
    assert abs(tree - used) < 0.05, (tree, used)      # the kernel's two counts agree
    tree, own, used = _measure("sleep")
    assert tree < 0.2 and abs(tree - used) < 0.05, (tree, used)


def test_every_thread_is_counted():
    tree, own, _ = _measure("thread")       # one thread exited: counted to within 4 ticks
    assert own >= 0.5 and own - 4 / cputime.TICK - 0.02 <= tree <= own + 0.02, (tree, own)


def test_the_clock_does_not_wobble_after_a_thread_has_exited():
    """Readings of a process whose exited thread is known only in ticks: never backwards,
    and never faster than the one running thread can go (a tick's rounding would be a
    10 ms jump between readings 2 ms apart)."""
    code = ("import threading, time\n"
            "def burn(s):\n    t = time.thread_time()\n"
            "    while time.thread_time() - t < s: pass\n"
            "t = threading.Thread(target=burn, args=(0.25,)); t.start(); t.join()\n"
            "print('ready', flush=True)\nburn(3.0)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        clock = cputime.TreeClock(p.pid)
        readings = []
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            # wall time on both sides of each reading: this process may be descheduled
            # between the two clocks (a loaded machine), and only the outer span bounds it
            before = time.monotonic()
            cpu = clock()
            readings.append((before, cpu, time.monotonic()))
            time.sleep(0.002)
    finally:
        p.kill()
        p.wait()
    assert readings[0][1] >= 0.25 - 4 / cputime.TICK         # the exited thread is in it
    for (b0, c0, _), (_, c1, a1) in zip(readings, readings[1:], strict=False):
        assert 0 <= c1 - c0 <= (a1 - b0) + 0.003, (c1 - c0, a1 - b0)


def test_a_thread_that_exits_between_two_readings_does_not_take_its_time_back():
    """A thread seen alive (its 0.25 s known to the nanosecond) that exits before the next
    reading: its time moves into the process's tick count, which the clock estimates low by
    up to 2 n + 2 ticks -- the clock used to step back by that much (28 ms, seen in make
    test under load).  Now the second reading is at least the first."""
    code = ("import sys, threading, time\n"
            "go, burnt = threading.Event(), threading.Event()\n"
            "def burn():\n    t = time.thread_time()\n"
            "    while time.thread_time() - t < 0.25: pass\n    burnt.set(); go.wait()\n"
            "t = threading.Thread(target=burn); t.start()\n"
            "burnt.wait(); print('ready', flush=True)\n"
            "sys.stdin.readline(); go.set(); t.join()\n"
            "print('joined', flush=True)\nsys.stdin.readline()\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        tasks = Path(f"/proc/{p.pid}/task")
        assert len(list(tasks.iterdir())) == 2           # the burnt thread is alive, blocked
        clock = cputime.TreeClock(p.pid)
        first = clock()
        assert first >= 0.25 - 0.02, first
        p.stdin.write("\n")
        p.stdin.flush()
        assert p.stdout.readline().strip() == "joined"
        deadline = time.monotonic() + 10
        while len(list(tasks.iterdir())) > 1:            # the OS thread is gone, not only joined
            assert time.monotonic() < deadline, "the thread did not exit"
            time.sleep(0.005)
        second = clock()
        assert second >= first, (first, second)
        assert second - first < 0.05, (first, second)    # and it did not jump forward either
    finally:
        p.kill()
        p.wait()


def test_a_live_grandchild_is_counted():
    tree, own, _ = _measure("grandchild")
    assert tree >= own + 0.3 - 0.02, (tree, own)     # own: the child alone


def test_a_reaped_grandchild_is_counted_through_its_parent():
    tree, own, _ = _measure("reaped")
    # process_time() of the child excludes its reaped child's 0.3 s; cutime holds it
    assert tree >= own + 0.3 - 0.05, (tree, own)


def test_host_pid_finds_a_process_by_its_pid_in_a_namespace():
    unshare = subprocess.run(["unshare", "--help"], capture_output=True)
    if unshare.returncode != 0 or subprocess.run(
            ["unshare", "--pid", "--fork", "--map-root-user", "true"],
            capture_output=True).returncode != 0:
        pytest.skip("no unprivileged PID namespaces here")
    # in the new namespace the child of unshare is PID 1; its own child PID 2
    p = subprocess.Popen(["unshare", "--pid", "--fork", "--map-root-user", "sh", "-c",
                          "sleep 30 & echo ready; wait"], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        one, two = cputime.host_pid(p.pid, 1), cputime.host_pid(p.pid, 2)
        assert one is not None and two is not None and one != two
        def parent(pid):
            line = [x for x in Path(f"/proc/{pid}/status").read_text().splitlines()
                    if x.startswith("PPid:")][0]
            return int(line.split()[1])
        assert parent(one) == p.pid and parent(two) == one    # unshare -> PID 1 -> PID 2
        assert cputime.host_pid(p.pid, 99) is None
    finally:
        p.kill()
        p.wait()


LOAD = "import time\nend = time.monotonic() + 3\nwhile time.monotonic() < end:\n    pass"
BURN = '''

def burn(seconds):
    """Busy for ``seconds`` of its own CPU; returns the CPU seconds it measured."""
    import time
    t0 = time.process_time()
    while time.process_time() - t0 < seconds:
        pass
    return time.process_time() - t0


def nap(seconds):
    import time
    time.sleep(seconds)
    return 0.0
'''


def test_the_student_clock_counts_the_worker_not_the_machine(mode):
    """Student.clock() in a sandbox (fresh and forked from the zygote): a call that burns
    0.3 s of CPU moves it by that much; one that sleeps 0.3 s, while four busy loops load
    the machine beside it, hardly at all."""
    with tempfile.TemporaryDirectory() as tmp:
        sub = make_submission(Path(tmp) / "sub", appended=BURN)
        # A generous call deadline: the test is about what the clock counts, and 0.3 s
        # of CPU may take well over FAST's 1 s of wall time on a loaded machine.
        session = Session("nis_lab", sub, Path(tmp) / "capture.txt", ref=nis_lab,
                          limits=replace(FAST, call_seconds=10.0),
                          preimport=lab_record("nis_lab").preimport, zygote=mode).start()
        try:
            student = Student(lambda: session)
            clock = student.clock()
            assert clock.cpu
            t0 = clock.read()
            own = student.burn(0.3)
            burned = clock.read() - t0
            assert own >= 0.3 and own - 0.02 <= burned < own + 0.1, (own, burned)
            loads = [subprocess.Popen([sys.executable, "-c", LOAD]) for _ in range(4)]
            try:
                t0 = clock.read()
                student.nap(0.3)
                napped = clock.read() - t0
            finally:
                for p in loads:
                    p.kill()
                    p.wait()
            assert napped < 0.05, napped
        finally:
            session.close()
