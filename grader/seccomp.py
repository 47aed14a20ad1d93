"""The sandbox's seccomp filter: no new user namespace (issue 27, item 19).

As root the grader needs no user namespace, and once a worker has dropped to its own
uid it has no capability in the host's; but an unprivileged process may still create
a user namespace of its own (where the kernel allows that), and inside it holds every
capability over it -- the kernel's largest attack surface open to unprivileged code.
bubblewrap's ``--disable-userns`` would close it, but it needs ``--unshare-user``, which
as root would cost the workers their uid switch.  So a seccomp filter, given to
bubblewrap (``--seccomp FD``) and inherited by everything in the sandbox, fails with
EPERM every ``unshare`` and ``clone`` that asks for ``CLONE_NEWUSER``, fails ``clone3``
with ENOSYS (its flags sit in memory a filter cannot read; the C library then falls
back to ``clone``, as under Docker's default profile), and on x86_64 refuses the x32
system-call numbers outright (the same ``unshare`` under another number).  The zygote's
own namespaces (mount, PID, IPC, UTS) are untouched.

Classic BPF, as ``linux/filter.h`` and ``linux/seccomp.h`` define it; ``seccomp_data``
holds the call's number at offset 0, the architecture at 4, ``args[0]`` at 16 (its low
32 bits on these little-endian machines, where every clone flag lives).
"""

from __future__ import annotations

import platform
import struct

__all__ = ["deny_user_namespaces", "supported"]

BPF_LD_W_ABS, BPF_JEQ_K, BPF_JGE_K, BPF_JSET_K, BPF_RET_K = 0x20, 0x15, 0x35, 0x45, 0x06
SECCOMP_RET_ALLOW, SECCOMP_RET_ERRNO = 0x7FFF0000, 0x00050000
EPERM, ENOSYS = 1, 38
CLONE_NEWUSER = 0x10000000
X32_SYSCALL_BIT = 0x40000000


class Arch:
    """An architecture's audit id and the numbers of the calls the filter looks at."""

    def __init__(self, audit: int, unshare: int, clone: int, clone3: int, x32: bool) -> None:
        self.audit, self.unshare, self.clone, self.clone3, self.x32 = (audit, unshare, clone,
                                                                       clone3, x32)


ARCHES = {"x86_64": Arch(0xC000003E, unshare=272, clone=56, clone3=435, x32=True),
          "aarch64": Arch(0xC00000B7, unshare=97, clone=220, clone3=435, x32=False)}


def supported() -> bool:
    return platform.machine() in ARCHES


def deny_user_namespaces(machine: str | None = None) -> bytes:
    """The filter program, for this machine's architecture (KeyError for another)."""
    a = ARCHES[machine or platform.machine()]

    def op(code: int, k: int, jt: int = 0, jf: int = 0) -> bytes:
        return struct.pack("<HBBI", code, jt, jf, k)

    allow = op(BPF_RET_K, SECCOMP_RET_ALLOW)
    eperm = op(BPF_RET_K, SECCOMP_RET_ERRNO | EPERM)
    enosys = op(BPF_RET_K, SECCOMP_RET_ERRNO | ENOSYS)
    prog = [
        op(BPF_LD_W_ABS, 4),                              # 0: the architecture
        op(BPF_JEQ_K, a.audit, 1, 0),                     # 1
        eperm,                                            # 2: any other ABI: refused
        op(BPF_LD_W_ABS, 0),                              # 3: the call's number
        # 4: x32 numbers (x86_64 only; elsewhere a comparison that never holds)
        op(BPF_JGE_K, X32_SYSCALL_BIT if a.x32 else 0xFFFFFFFF, 5, 0),   # -> 10
        op(BPF_JEQ_K, a.clone3, 6, 0),                    # 5 -> 12
        op(BPF_JEQ_K, a.unshare, 1, 0),                   # 6 -> 8
        op(BPF_JEQ_K, a.clone, 0, 3),                     # 7 -> 8, else -> 11
        op(BPF_LD_W_ABS, 16),                             # 8: flags (both calls' first arg)
        op(BPF_JSET_K, CLONE_NEWUSER, 0, 1),              # 9: -> 10, else -> 11
        eperm,                                            # 10
        allow,                                            # 11
        enosys,                                           # 12
    ]
    return b"".join(prog)
