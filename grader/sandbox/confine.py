"""What a worker does to itself before the student's code runs.

None of this is the security boundary -- bubblewrap's namespaces and the
trusted side's checks are.  The limits make hostile code fail fast (an
allocation bomb hits ``RLIMIT_AS``, a busy loop ``RLIMIT_CPU``), and as root
the worker gives up its last capabilities for a uid of its own.
"""

from __future__ import annotations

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


def no_new_privs() -> None:
    """No setuid binary can give back what was dropped."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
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
    """As root inside bubblewrap (CAP_SYS_ADMIN kept for this): a /tmp of our own over
    bubblewrap's, capped in bytes and in files, and the working directory moved into it."""
    if cfg.tmp_bytes is None or os.getuid() != 0:
        return
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.mount(b"tmpfs", b"/tmp", b"tmpfs", ctypes.c_ulong(2 | 4),    # MS_NOSUID | MS_NODEV
                  tmp_options(cfg).encode()) != 0:
        raise SystemExit(f"could not mount /tmp: {os.strerror(ctypes.get_errno())}")
    os.chdir("/tmp")


def confine(cfg: WorkerConfig) -> None:
    """All of the above, in the order that works: /tmp, uid, no new privileges, limits."""
    private_tmp(cfg)
    drop_privileges(cfg.uid)
    no_new_privs()
    set_limits(cfg)
