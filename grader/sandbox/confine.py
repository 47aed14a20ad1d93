"""What a worker does to itself before the student's code runs.

None of this is the security boundary -- bubblewrap's namespaces and the
trusted side's checks are.  The limits make hostile code fail fast (an
allocation bomb hits ``RLIMIT_AS``, a busy loop ``RLIMIT_CPU``).  The worker
starts with one capability it needs once -- ``CAP_SYS_ADMIN`` to mount its
own ``/tmp`` capped in files -- and gives it up before the student's code runs:
as root by moving to a uid of its own (which clears every capability), as an
ordinary user (bubblewrap's user namespace) by clearing its capability sets.
"""

from __future__ import annotations

import ctypes
import os
import resource
import signal

from .protocol import WorkerConfig

PR_SET_NO_NEW_PRIVS = 38


def drop_privileges(uid: int | None) -> None:
    """As root inside bubblewrap we hold only CAP_SETUID/CAP_SETGID: use them once."""
    if uid is None or os.getuid() != 0:
        return
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)        # clears every capability (no KEEP_CAPS)
    if os.getuid() == 0:
        raise SystemExit("could not drop root")


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None, use_errno=True)


CAP_SYS_ADMIN = 21
CLONE_NEWNS = 0x00020000
MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC = 1, 2, 4, 8
PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL = 47, 4
_CAP_VERSION_3 = 0x20080522


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                ("inheritable", ctypes.c_uint32)]


def capabilities() -> dict[str, int]:
    """This process's effective, permitted and inheritable capability sets (capget: the
    student's code sees no /proc to read them from)."""
    data = (_CapData * 2)()
    if _libc().capget(ctypes.byref(_CapHeader(_CAP_VERSION_3, 0)), data) != 0:
        raise SystemExit(f"capget failed: {os.strerror(ctypes.get_errno())}")
    return {k: getattr(data[0], k) | getattr(data[1], k) << 32
            for k in ("effective", "permitted", "inheritable")}


def holds(cap: int) -> bool:
    return bool(capabilities()["effective"] >> cap & 1)


def drop_capabilities() -> None:
    """Empty the effective, permitted, inheritable and ambient sets (no privilege needed
    to give capabilities up); refuse to go on if any is left.  (The ambient set is a
    subset of permitted and inheritable: empty once they are.)"""
    libc = _libc()
    libc.prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)
    if libc.capset(ctypes.byref(_CapHeader(_CAP_VERSION_3, 0)), (_CapData * 2)()) != 0:
        raise SystemExit(f"could not drop capabilities: {os.strerror(ctypes.get_errno())}")
    left = {k: v for k, v in capabilities().items() if v}
    if left:
        raise SystemExit(f"capabilities left after dropping them: {left}")


def no_new_privs() -> None:
    """No setuid binary can give back what was dropped."""
    try:
        _libc().prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _cap(which: int, value: int | None) -> None:
    if value is None:
        return
    _, hard = resource.getrlimit(which)
    value = int(value)
    if hard != resource.RLIM_INFINITY:
        value = min(value, hard)
    # RLIMIT_CPU: SIGXCPU at the soft limit, SIGKILL 2 s later
    resource.setrlimit(which, (value, value + 2 if which == resource.RLIMIT_CPU else value))


def set_limits(cfg: WorkerConfig) -> None:
    """The resource limits of ``cfg``; no core files; a full output file is an error, not a kill."""
    _cap(resource.RLIMIT_AS, cfg.mem_bytes)
    _cap(resource.RLIMIT_CPU, cfg.cpu_seconds)
    _cap(resource.RLIMIT_FSIZE, cfg.fsize_bytes)
    _cap(resource.RLIMIT_NOFILE, cfg.nofile)
    _cap(resource.RLIMIT_CORE, 0)
    _cap(resource.RLIMIT_NPROC, cfg.nproc)
    # a full output file should raise OSError(EFBIG) in print(), not kill us
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def tmp_options(cfg: WorkerConfig) -> str:
    """The tmpfs options of a private /tmp: its size and how many files it may hold.

    An empty file costs no bytes of a tmpfs's ``size`` but an inode and a
    dentry of the host's kernel memory; ``nr_inodes`` is what bounds those.
    """
    opts = f"size={cfg.tmp_bytes},mode=1777"
    if cfg.tmp_inodes is not None:
        opts += f",nr_inodes={int(cfg.tmp_inodes)}"
    return opts


def private_tmp(cfg: WorkerConfig) -> None:
    """With CAP_SYS_ADMIN (kept by bubblewrap for this, as root or in the user namespace
    of an ordinary user): a /tmp of our own over bubblewrap's, capped in bytes and in
    files, and the working directory moved into it."""
    if cfg.tmp_bytes is None:
        return
    if not holds(CAP_SYS_ADMIN):
        raise SystemExit("cannot mount /tmp: the sandbox did not keep CAP_SYS_ADMIN")
    libc = _libc()
    # In an ordinary user's sandbox the kernel refuses a new mount in the mount namespace
    # bubblewrap set up (EPERM once it has built /dev), and allows it in a copy of it.
    if os.getuid() != 0 and libc.unshare(CLONE_NEWNS) != 0:
        raise SystemExit(f"could not unshare the mounts: {os.strerror(ctypes.get_errno())}")
    if libc.mount(b"tmpfs", b"/tmp", b"tmpfs", ctypes.c_ulong(MS_NOSUID | MS_NODEV),
                  tmp_options(cfg).encode()) != 0:
        raise SystemExit(f"could not mount /tmp: {os.strerror(ctypes.get_errno())}")
    os.chdir("/tmp")


PROC_COVER = "size=4k,nr_inodes=8,mode=0555"


def hide_proc(cfg: WorkerConfig) -> None:
    """In the sandbox, holding CAP_SYS_ADMIN (``cfg.tmp_bytes`` is set exactly then: never
    for a worker running on the host, nor under a setuid bubblewrap that lends an
    ordinary user no capability), cover /proc with an empty read-only tmpfs.
    bubblewrap's /proc shows the bind mounts' host paths (``/proc/self/mountinfo``) and
    PID 1's command line; nothing the worker or the student's code needs is in it."""
    if cfg.tmp_bytes is None:
        return
    libc = _libc()
    if libc.mount(b"tmpfs", b"/proc", b"tmpfs",
                  ctypes.c_ulong(MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC),
                  PROC_COVER.encode()) != 0:
        raise SystemExit(f"could not cover /proc: {os.strerror(ctypes.get_errno())}")


def confine(cfg: WorkerConfig) -> None:
    """All of the above, in the order that works: /tmp and /proc (with CAP_SYS_ADMIN), uid,
    capabilities, no new privileges, limits."""
    private_tmp(cfg)
    hide_proc(cfg)
    drop_privileges(cfg.uid)
    drop_capabilities()              # as root already none left; as a user, CAP_SYS_ADMIN
    no_new_privs()
    set_limits(cfg)
