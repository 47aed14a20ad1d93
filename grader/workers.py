"""Handles on the sandboxed processes, from the trusted side: a worker, a zygote,
a worker forked from a zygote.

A :class:`Worker` is the trusted end of one channel: it sends typed messages
(:mod:`grader.sandbox.protocol`) and receives them with a deadline, and any
failure -- the process exited, was killed, sent bytes that are not a
well-formed message of an expected kind, or missed the deadline -- kills it
and raises :class:`WorkerDied` (:class:`CallTimeout` for the deadline).
"""

from __future__ import annotations

import itertools
import json
import os
import select
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import cgroups, cputime
from .launch import (
    BOX_SUB,
    HERE,
    _real,
    box_env,
    bwrap_command,
    container_submission,
    container_view,
    entry_argv,
    host_runtime_path,
    kill_uid,
    sandbox_fds,
    sandbox_mode,
    tmp_capped,
)
from .limits import Limits
from .sandbox import channel
from .sandbox.protocol import Files, Message, WorkerConfig, decode

__all__ = ["WorkerDied", "CallTimeout", "Worker", "ProcessWorker", "ForkedWorker", "Zygote",
           "worker_config", "next_uid", "uid_range", "UIDS_ENV"]

#: The uids workers run as (root only): ``GRADER_UIDS="first-last"``, default 60000-64999.
#: Choose a range no real account on the grading machine uses.
UIDS_ENV = "GRADER_UIDS"
DEFAULT_UIDS = (60000, 64999)
_serial = itertools.count()
POLL_SECONDS = 0.5                   # how often a wait checks that the worker still lives


class WorkerDied(RuntimeError):
    """The worker exited, was killed, or broke the protocol."""


class CallTimeout(WorkerDied):
    """The worker did not answer before its deadline (and has been killed)."""


def uid_range() -> range:
    """The uids workers may run as (``GRADER_UIDS``, else 60000-64999)."""
    first, last = DEFAULT_UIDS
    chosen = os.environ.get(UIDS_ENV, "")
    if chosen:
        try:
            first, last = (int(x) for x in chosen.split("-"))
        except ValueError:
            raise ValueError(f"{UIDS_ENV} must be 'first-last'; got {chosen!r}") from None
    if not 1000 <= first <= last < 2 ** 31:
        raise ValueError(f"{UIDS_ENV}: a range of unprivileged uids; got {first}-{last}")
    return range(first, last + 1)


def next_uid() -> int:
    """A uid for the next worker, distinct from this process's recent ones (root only)."""
    uids = uid_range()
    return uids[(os.getpid() * 7 + next(_serial)) % len(uids)]


def worker_config(limits: Limits, sub_root: str, preimport: tuple[str, ...] = (),
                  uid: int | None = None, tmp_bytes: int | None = None,
                  cgroup: bool = True) -> WorkerConfig:
    """The one place a worker's configuration is built from the :class:`Limits`.

    ``tmp_bytes`` set: the worker (or the zygote's child) mounts its own ``/tmp``
    of that size holding at most :attr:`Limits.tmp_inodes` files and folders.
    ``cgroup`` false: no cgroup bounds the worker's tree, so its process limit is
    the tighter :attr:`Limits.nproc_without_cgroup`.
    """
    nproc = limits.nproc if cgroup else min(limits.nproc, limits.nproc_without_cgroup)
    return WorkerConfig(sub_root=sub_root, preimport=preimport,
                        mem_bytes=limits.mem_bytes, cpu_seconds=limits.cpu_seconds,
                        fsize_bytes=limits.fsize_bytes, nofile=limits.nofile,
                        nproc=nproc if uid is not None else None,
                        tmp_bytes=tmp_bytes,
                        tmp_inodes=limits.tmp_inodes if tmp_bytes is not None else None,
                        uid=uid)


class Worker:
    """The trusted end of one worker's channel (see the module docstring)."""

    def __init__(self, lab: str, sub_dir: Path, capture: Path, limits: Limits) -> None:
        self.lab = lab
        self.sub_dir = Path(sub_dir)          # holds <lab>/ (the whitelisted copy)
        self.capture = Path(capture)          # the student's stdout + stderr
        self.limits = limits
        self.started = 0.0
        self._clock: cputime.TreeClock | None = None   # its CPU clock, made on first read
        self.cgroup: cgroups.Cgroup | None = None      # its whole tree's limits, if any

    # -- what each kind provides ---------------------------------------------
    def start(self) -> Worker:
        raise NotImplementedError

    def kill(self) -> None:
        raise NotImplementedError

    def _fds(self) -> tuple[int, int]:
        """(read fd, write fd) of the channel."""
        raise NotImplementedError

    def _exited(self) -> bool:
        raise NotImplementedError

    def _death_reason(self, exc: BaseException) -> str:
        return "exited or was killed"

    def host_root(self) -> int | None:
        """The host pid of the worker's outermost process (its sandbox), if known."""
        return None

    def cpu_seconds(self) -> float | None:
        """CPU seconds the worker's processes have used so far, counted by the host's
        kernel: its cgroup's count where it has one (every process of the tree, one that
        left it by a new session or a dead parent too), else the process tree's
        (:mod:`grader.cputime`); ``None`` where neither can be read."""
        if self.cgroup is not None and (used := self.cgroup.cpu_seconds()) is not None:
            return used
        root = self.host_root()
        if root is None or not cputime.available():
            return None
        if self._clock is None or self._clock.pid != root:
            self._clock = cputime.TreeClock(root)
        return self._clock()

    # -- the channel, with deadlines ---------------------------------------------
    def _delays(self) -> dict[int, float] | None:
        """Each process's run-queue wait so far (:func:`cputime.run_delays`), or None."""
        root = self.host_root()
        if root is None or not cputime.available():
            return None
        return cputime.run_delays(root)

    def _stolen(self, base: dict[int, float]) -> float:
        """The most any of the worker's processes has waited for a CPU since ``base``."""
        now = self._delays() or {}
        return max((now[p] - base.get(p, 0.0) for p in now), default=0.0)

    def _waiter(self, deadline: float, write: bool = False) -> channel.Wait:
        """A wait hook for the channel: until ``fd`` is readable (writable), the worker
        exits, or ``deadline`` passes (:class:`CallTimeout`).

        A deadline counts the worker's own time, not a neighbour's: when it passes,
        it moves on by as long as the worker's processes waited, runnable, for a CPU
        since the wait began (the kernel's run-queue delay, not the wall clock) -- at
        most once more the whole span, so that no wait is unbounded.  A worker that
        sleeps or blocks waits for no CPU and gets nothing more."""
        began = time.monotonic()
        span = max(0.0, deadline - began)
        base = None if write else self._delays()
        extended = 0.0

        def ready(fd: int, timeout: float) -> bool:
            r, w, _ = select.select([] if write else [fd], [fd] if write else [], [], timeout)
            return bool(r or w)

        def wait(fd: int) -> None:
            nonlocal extended
            while True:
                left = deadline + extended - time.monotonic()
                if left <= 0 and base is not None and extended < span:
                    more = min(span, self._stolen(base))
                    if more > extended + 1e-3:
                        extended = more
                        continue
                if left <= 0:
                    raise CallTimeout("the worker did not read or answer before the deadline"
                                      if write else "no answer before the deadline")
                if ready(fd, min(left, POLL_SECONDS)):
                    return
                if self._exited():
                    # exited: drain whatever is buffered, then EOF
                    if not write and ready(fd, 0):
                        return
                    raise EOFError("worker exited")
        return wait

    def recv(self, deadline: float, *kinds: type[Message]) -> Message:
        """The next message, which must be one of ``kinds``, before ``deadline`` (monotonic)."""
        try:
            return decode(channel.read_frame(self._fds()[0], self._waiter(deadline)), *kinds)
        except CallTimeout:
            self.kill()
            raise
        except (EOFError, OSError, channel.ProtocolError) as exc:
            self.kill()
            raise WorkerDied(self._death_reason(exc)) from None

    def send(self, msg: Message, deadline: float | None = None) -> None:
        """Send one message before ``deadline`` (monotonic; default: one call's time from
        now).  Its encoding is checked by :func:`channel.encode`; a worker that stops
        reading (a full pipe) is killed when the deadline passes (:class:`CallTimeout`)."""
        data = channel.encode(msg.wire())
        if deadline is None:
            deadline = time.monotonic() + self.limits.call_seconds
        try:
            fd = self._fds()[1]
            if os.get_blocking(fd):
                os.set_blocking(fd, False)     # the wait hook, not the kernel, decides how long
            channel.write_frame(fd, data, self._waiter(deadline, write=True))
        except CallTimeout:
            self.kill()
            raise
        except (OSError, EOFError) as exc:
            self.kill()
            raise WorkerDied(self._death_reason(exc)) from None

    def start_deadline(self) -> float:
        """When the greeting must have arrived."""
        return self.started + self.limits.start_seconds

    def close(self) -> None:
        # No goodbye: the worker holds nothing worth flushing, and SIGKILL on
        # the sandbox ends it (and anything it started) at once.
        self.kill()


def _joiner(cg: cgroups.Cgroup | None):
    """A ``preexec_fn`` that moves the child into ``cg`` before it executes anything:
    raw writes of a path list made beforehand (between fork and exec nothing else is
    safe), and an exception -- Popen then fails, and no worker runs unbounded."""
    if cg is None:
        return None
    paths = [str(d / "cgroup.procs") for d in cg.dirs.values()]

    def join() -> None:
        me = str(os.getpid()).encode()
        for path in paths:
            fd = os.open(path, os.O_WRONLY)
            try:
                os.write(fd, me)
            finally:
                os.close(fd)
    return join


class ProcessWorker(Worker):
    """A worker in a sandbox of its own (or, unsafe, a plain subprocess)."""

    def __init__(self, lab: str, sub_dir: Path, capture: Path, limits: Limits,
                 sandboxed: bool = True, preimport: tuple[str, ...] = ()) -> None:
        super().__init__(lab, sub_dir, capture, limits)
        self.sandboxed = sandboxed
        self.preimport = tuple(preimport)     # trusted imports done before the student's
        self.proc: subprocess.Popen[bytes] | None = None
        self.uid: int | None = None           # container mode: the uid all its processes have

    def start(self) -> ProcessWorker:
        fds: tuple[int, ...] = ()
        self.cgroup = cgroups.create(self.limits) if self.sandboxed else None
        bounded = self.cgroup is not None
        if self.sandboxed and sandbox_mode() == "container":
            # The platform's container is the boundary: the worker starts as root outside
            # any namespace, with only its copy of the submission, the sandbox package and
            # NumPy/SciPy readable to it, and drops to a uid of its own (confine) before
            # the student's package is imported; every process of that uid dies with it.
            self.uid = next_uid()
            kill_uid(self.uid)                       # nothing left from an earlier worker
            sub, home = container_submission(self.sub_dir, self.uid)
            view = container_view()
            cfg = worker_config(self.limits, str(sub), self.preimport, uid=self.uid,
                                cgroup=bounded)
            cmd = entry_argv(_real(sys.executable), "worker", [self.lab, cfg.to_json()],
                             root=str(view.grader), runtime=(str(view.runtime),))
            env, cwd = {**box_env(), "HOME": str(home)}, str(home)
        elif self.sandboxed:
            root = os.geteuid() == 0
            cfg = worker_config(self.limits, BOX_SUB, self.preimport,
                                uid=next_uid() if root else None,
                                tmp_bytes=self.limits.tmp_bytes if tmp_capped() else None,
                                cgroup=bounded)
            box = bwrap_command([self.lab, cfg.to_json()], self.sub_dir, self.limits)
            fds = sandbox_fds(box)
            cmd, env, cwd = box.argv(fds[0]), {}, None
        else:
            cfg = worker_config(self.limits, str(self.sub_dir), self.preimport)
            cmd = entry_argv(_real(sys.executable), "worker", [self.lab, cfg.to_json()],
                             root=str(HERE), runtime=host_runtime_path())
            env, cwd = box_env(), str(self.sub_dir)
        try:
            with open(self.capture, "ab") as out:
                self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                             stderr=out, env=env, cwd=cwd, close_fds=True,
                                             pass_fds=fds, start_new_session=True,
                                             preexec_fn=_joiner(self.cgroup))
        finally:
            for fd in fds:
                os.close(fd)
        self.started = time.monotonic()
        return self

    def _fds(self) -> tuple[int, int]:
        assert self.proc is not None and self.proc.stdout and self.proc.stdin
        return self.proc.stdout.fileno(), self.proc.stdin.fileno()

    def _exited(self) -> bool:
        return self.proc is None or self.proc.poll() is not None

    def host_root(self) -> int | None:
        return self.proc.pid if self.proc is not None and not self._exited() else None

    def _death_reason(self, exc: BaseException) -> str:
        code = self.proc.poll() if self.proc else None
        if code is None:
            return f"broke the protocol ({type(exc).__name__})"
        if code < 0:
            try:
                return f"was killed by {signal.Signals(-code).name}"
            except ValueError:
                return f"was killed by signal {-code}"
        return f"exited with status {code}"

    def kill(self) -> None:
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            # bwrap's own process group; --die-with-parent and the PID namespace
            # take every process the submission started down with it
            for end in (lambda: os.killpg(p.pid, signal.SIGKILL), p.kill):
                try:
                    end()
                except (ProcessLookupError, PermissionError):
                    pass
        if self.uid is not None:
            # no PID namespace in container mode: a child in a session of its own outlives
            # the process group, not the uid
            kill_uid(self.uid)
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass
        if self.cgroup is not None:
            self.cgroup.remove()             # kills whatever of the tree is left
            self.cgroup = None
        for f in (p.stdin, p.stdout):
            if f is not None:
                f.close()


# --------------------------------------------------------------------------
# a warm sandbox that forks one isolated worker per submission (batch, root)
# --------------------------------------------------------------------------

class Zygote:
    """One long-lived sandbox per batch job; ``grader/sandbox/zygote.py`` sets up each child."""

    def __init__(self, limits: Limits | None = None, preimport: tuple[str, ...] = ()) -> None:
        self.limits = limits or Limits()
        self.preimport = tuple(preimport)
        self.proc: subprocess.Popen[bytes] | None = None
        self.sock: socket.socket | None = None
        self.warm = False                        # answered a ping since it started

    def start(self) -> Zygote:
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        cfg = worker_config(self.limits, BOX_SUB, self.preimport)
        box = bwrap_command([cfg.to_json()], None, self.limits, entry="zygote",
                            extra_caps=("CAP_SYS_ADMIN", "CAP_KILL"))
        fds = sandbox_fds(box)
        try:
            self.proc = subprocess.Popen(box.argv(fds[0]), stdin=theirs.fileno(),
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                         env={}, close_fds=True, pass_fds=fds,
                                         start_new_session=True)
        finally:
            for fd in fds:
                os.close(fd)
        theirs.close()
        self.sock = ours
        return self

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None and self.sock is not None

    def _ask(self, request: dict, fds: list[int], timeout: float) -> int:
        """One control request; the zygote's 4-byte answer."""
        assert self.sock is not None
        socket.send_fds(self.sock, [json.dumps(request).encode()], fds)
        self.sock.settimeout(timeout)
        try:
            reply = self.sock.recv(4)
        finally:
            self.sock.settimeout(None)
        if len(reply) != 4:
            raise WorkerDied("the zygote did not answer")
        return struct.unpack(">i", reply)[0]

    def spawn(self, lab: str, cfg: WorkerConfig, capture: Path) -> tuple[int, int, int]:
        """Fork a child for one submission; returns (pid, write fd, read fd)."""
        if not self.warm:                        # its warm-up is no submission's start-up
            if not self.ready(self.limits.job_seconds):
                raise WorkerDied("the zygote did not warm up")
            self.warm = True
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out = os.open(capture, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        try:
            pid = self._ask({"op": "spawn", "lab": lab, "cfg": cfg.to_json()},
                            [req_r, rep_w, out], self.limits.start_seconds)
        except (OSError, WorkerDied) as exc:
            for fd in (req_w, rep_r):
                os.close(fd)
            raise WorkerDied(f"the zygote failed ({type(exc).__name__})") from None
        finally:
            for fd in (req_r, rep_w, out):
                os.close(fd)
        return pid, req_w, rep_r

    def ready(self, timeout: float) -> bool:
        """Wait until the zygote has imported what it preloads and answers (its warm-up
        is no submission's start-up time)."""
        try:
            self.warm = self.alive() and self._ask({"op": "ping"}, [], timeout) == 0
        except (OSError, WorkerDied):
            self.warm = False
        return self.warm

    def kill_child(self, pid: int) -> None:
        try:
            self._ask({"op": "kill", "pid": pid}, [], 5)
        except (OSError, WorkerDied):
            self.close()                         # a zygote that cannot kill is not kept

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            self.proc.wait(timeout=5)


class ForkedWorker(Worker):
    """A worker forked by a :class:`Zygote`: the same channel, its own namespaces."""

    def __init__(self, lab: str, sub_dir: Path, capture: Path, limits: Limits,
                 zygote: Zygote) -> None:
        super().__init__(lab, sub_dir, capture, limits)
        self.zygote = zygote
        self.pid: int | None = None
        self.fds: tuple[int, int] | None = None
        self.dead = False
        self._host: int | None = None          # self.pid as the host sees it

    def start(self) -> ForkedWorker:
        self.cgroup = cgroups.create(self.limits)
        cfg = worker_config(self.limits, BOX_SUB, uid=next_uid(), tmp_bytes=self.limits.tmp_bytes,
                            cgroup=self.cgroup is not None)
        self.started = time.monotonic()
        self.pid, wfd, rfd = self.zygote.spawn(self.lab, cfg, self.capture)
        self.fds = (rfd, wfd)
        if self.cgroup is not None:
            # the child waits for its files before it imports anything of the student's:
            # into its cgroup now, or not at all
            host = self.host_root()
            try:
                if host is None:
                    raise OSError("the zygote's child has no host pid")
                # the intermediate and the namespace's PID 1 it has already forked (the
                # worker itself): a cgroup holds what forks after joining, not before
                for pid in cputime.subtree(host):
                    self.cgroup.add(pid)
            except OSError as exc:
                self.kill()
                raise WorkerDied(f"the worker could not join its cgroup ({exc})") from None
        files = {path.relative_to(self.sub_dir).as_posix():
                 np.frombuffer(path.read_bytes(), dtype=np.uint8)
                 for path in sorted(self.sub_dir.rglob("*.py"))}
        self.send(Files(files), self.start_deadline())
        return self

    def _fds(self) -> tuple[int, int]:
        if self.fds is None:
            raise OSError("the worker is closed")
        return self.fds

    def _exited(self) -> bool:
        return self.dead

    def host_root(self) -> int | None:
        # the zygote names its children by their pids in its own namespace
        if self.dead or self.pid is None or self.zygote.proc is None:
            return None
        if self._host is None:
            self._host = cputime.host_pid(self.zygote.proc.pid, self.pid)
        return self._host

    def kill(self) -> None:
        if self.pid is not None and not self.dead:
            self.dead = True
            if self.zygote.alive():
                self.zygote.kill_child(self.pid)
        if self.cgroup is not None:
            self.cgroup.remove()
            self.cgroup = None
        for fd in self.fds or ():
            try:
                os.close(fd)
            except OSError:
                pass
        self.fds = None
