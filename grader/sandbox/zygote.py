"""A warm sandbox that forks one fresh, isolated worker per submission.

Importing NumPy and SciPy costs more than grading a lab, so a batch job keeps
one bubblewrap sandbox alive in which this trusted process has imported them
(and installed the inverse spy) once.  For each submission it forks; the
child enters *new* mount, PID, IPC and UTS namespaces, becomes PID 1 of its
own namespace (everything the submission starts dies with it), mounts a
fresh private ``/sub``, ``/tmp`` and ``/proc``, receives the submission's
files from the trusted side over its own pipe (so they never pass through
this process's memory, and no later child can find them there), drops every
capability and switches to a uid no other submission uses, and only then
imports the student's package.  No student code ever runs in this process.

Only available when bubblewrap runs as root (it needs CAP_SYS_ADMIN here to
make the per-child namespaces); elsewhere the grader starts one sandbox per
submission instead.  Control messages arrive on a Unix socket (fd 0) with
the child's pipes attached as file descriptors.
"""

from __future__ import annotations

import ctypes
import json
import os
import select
import signal
import socket
import struct
import sys

from . import channel, worker
from .confine import (
    CLONE_NEWNS,
    MS_NODEV,
    MS_NOEXEC,
    MS_NOSUID,
    MS_RDONLY,
    PROC_COVER,
    drop_capabilities,
    drop_privileges,
    no_new_privs,
    set_limits,
    tmp_options,
)
from .protocol import Files, WorkerConfig, decode

CLONE_NEWUTS, CLONE_NEWIPC, CLONE_NEWPID = 0x4000000, 0x8000000, 0x20000000
MS_REMOUNT, MS_REC, MS_PRIVATE = 32, 16384, 1 << 18
PR_SET_PDEATHSIG, PR_CAPBSET_DROP = 1, 24

libc = ctypes.CDLL(None, use_errno=True)


def _check(ret: int, what: str) -> None:
    if ret != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{what}: {os.strerror(err)}")


def _mount(src: str | None, target: str, fstype: str | None, flags: int,
           data: str | None = None) -> None:
    _check(libc.mount(src.encode() if src else None, target.encode(),
                      fstype.encode() if fstype else None, ctypes.c_ulong(flags),
                      data.encode() if data else None), f"mount {target}")


def _write_files(files: Files) -> None:
    """The submission's sources into the fresh /sub (paths checked again here)."""
    for rel, data in sorted(files.files.items()):
        parts = rel.split("/")
        if not parts or any(not p or p in (".", "..") for p in parts):
            os._exit(3)
        path = os.path.join("/sub", *parts)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(data.tobytes())


def _child(lab: str, cfg: WorkerConfig, req: int, rep: int, out: int, life: int) -> None:
    """PID 1 of a fresh namespace: private mounts, the files, no privileges, serve."""
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    _mount("tmpfs", "/sub", "tmpfs", MS_NOSUID | MS_NODEV, "size=8m,mode=0755")
    _mount("tmpfs", "/tmp", "tmpfs", MS_NOSUID | MS_NODEV, tmp_options(cfg))
    # no /proc at all (its mountinfo names the host's paths): an empty read-only cover
    _mount("tmpfs", "/proc", "tmpfs", MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC, PROC_COVER)
    files = decode(channel.read_frame(req), Files)  # the submission, straight from the grader
    assert isinstance(files, Files)
    _write_files(files)
    _mount(None, "/sub", None, MS_REMOUNT | MS_RDONLY | MS_NOSUID | MS_NODEV)
    for cap in range(64):                           # nothing can be regained later
        libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0)
    drop_privileges(cfg.uid)
    drop_capabilities()                             # none left after the uid change: checked
    # changing uid clears the parent-death signal: arm it again, then make sure
    # the parent did not die in between (its death must take us with it)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if select.select([life], [], [], 0)[0]:        # EOF: the parent is already gone
        os._exit(6)
    os.close(life)
    no_new_privs()
    set_limits(cfg)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(out, 1)
    os.dup2(out, 2)
    for fd in (devnull, out):
        os.close(fd)
    worker.serve(lab, cfg, req, rep)


def _spawn(msg: dict, fds: list[int]) -> tuple[int, int]:
    """Fork the intermediate; returns (its pid, the pid of the namespace's PID 1)."""
    req, rep, out = fds
    tell_r, tell_w = os.pipe()
    pid = os.fork()
    if pid:
        for fd in fds + [tell_w]:
            os.close(fd)
        raw = os.read(tell_r, 4)
        os.close(tell_r)
        inner = struct.unpack(">i", raw)[0] if len(raw) == 4 else 0
        return pid, inner
    # intermediate: new namespaces, then fork the namespace's PID 1
    try:
        os.closerange(3, min(req, rep, out))
        for fd in range(3, 256):
            if fd not in (req, rep, out, tell_w):
                try:
                    os.close(fd)
                except OSError:
                    pass
        _check(libc.unshare(CLONE_NEWNS | CLONE_NEWPID | CLONE_NEWIPC | CLONE_NEWUTS), "unshare")
        # a lifeline: this process holds the write end until it dies, so the
        # child can tell whether its parent-death signal may already have fired
        life_r, life_w = os.pipe()
        inner = os.fork()
        if inner == 0:
            try:
                os.close(life_w)
                _child(msg["lab"], WorkerConfig.from_json(msg["cfg"]), req, rep, out, life_r)
            except BaseException:
                os._exit(4)
            os._exit(0)
        for fd in (req, rep, out, life_r):
            os.close(fd)
        os.write(tell_w, struct.pack(">i", inner))
        os.close(tell_w)
        _, status = os.waitpid(inner, 0)
        os._exit(os.waitstatus_to_exitcode(status) & 0xFF)
    except BaseException:
        os._exit(5)


def _reap(children: dict[int, int]) -> None:
    """Forget the submissions whose intermediate has exited."""
    for pid in list(children):
        try:
            if os.waitpid(pid, os.WNOHANG)[0]:
                children.pop(pid, None)
        except ChildProcessError:
            children.pop(pid, None)


def _kill(children: dict[int, int], pid: int) -> None:
    """End one submission: SIGKILL to its namespace's PID 1 (CAP_KILL: it runs as
    another uid), which ends every process in that namespace; then the intermediate."""
    if pid not in children:
        return
    for target in (children.pop(pid), pid):
        try:
            if target:
                os.kill(target, signal.SIGKILL)
        except ProcessLookupError:
            pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass


def main(argv: list[str] | None = None) -> None:
    """Serve the control socket (fd 0) until it closes.

    Requests are JSON: ``{"op": "spawn", "lab": ..., "cfg": WorkerConfig JSON}``
    with the child's request pipe, reply pipe and output file attached (the
    answer is the new intermediate's pid, 4 bytes), or ``{"op": "kill", "pid": ...}``
    (answered with 4 zero bytes once it is dead), or ``{"op": "ping"}`` (4 zero bytes: the
    zygote has warmed up).  Anything else ends the zygote.
    """
    cfg = WorkerConfig.from_json((argv or sys.argv)[1])
    worker.prepare(cfg)                             # NumPy, SciPy, the spy: once
    ctl = socket.socket(fileno=os.dup(0))
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    children: dict[int, int] = {}                   # intermediate pid -> its child's pid
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(ctl, 1 << 16, 3)
        except OSError:
            return
        if not data:
            return
        _reap(children)
        try:
            msg = json.loads(data)
        except ValueError:
            msg = {}
        if msg.get("op") == "spawn" and len(fds) == 3:
            pid, inner = _spawn(msg, list(fds))
            children[pid] = inner
            ctl.sendall(struct.pack(">i", pid))
            continue
        for fd in fds:
            os.close(fd)
        if msg.get("op") == "ping":                 # warmed up and listening
            ctl.sendall(struct.pack(">i", 0))
            continue
        if msg.get("op") != "kill":
            return
        _kill(children, msg.get("pid"))
        ctl.sendall(struct.pack(">i", 0))
