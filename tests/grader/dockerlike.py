"""Gradescope's container, emulated on this machine: root, Docker's default capabilities,
and Docker's default seccomp profile's ban on new namespaces.

Gradescope grades each submission in a Docker container.  There, ``run_autograder`` runs
as uid 0 with Docker's default capability set -- 14 capabilities, among them CAP_SETUID
and CAP_SETGID, but not CAP_SYS_ADMIN -- and under Docker's default seccomp profile, which
fails ``unshare``, ``setns`` and a ``clone`` asking for a new namespace with EPERM
(unless CAP_SYS_ADMIN is held), fails ``clone3`` with ENOSYS (so that the C library falls
back to ``clone``, whose flags a filter can read), and, through the missing capability,
``mount``.  That is why bubblewrap cannot start there (its first step is a new user or
mount namespace), and also why a switch to another uid still works: root keeps
CAP_SETUID, and every uid exists (the container's uid 0 is the host's, or one
user-namespace mapping of many uids).

The emulation: an outer bubblewrap, started as the host's root *without* a user
namespace (so root inside stays a real root that can switch to any uid), with a mount
and PID namespace of its own (a container has both), its bounding set cut to Docker's 14
(``--cap-drop ALL --cap-add ...``), and a seccomp filter (classic BPF, written out
below) that does to namespaces what Docker's profile does.  The network is the host's, as
a Docker container on the default bridge reaches the network (nothing here connects
anywhere).  The file system: ``/usr``, ``/etc``, a fresh ``/tmp``, ``/dev``, ``/proc``,
the fake ``/autograder`` read-write, and the project's virtual environment and its
interpreter read-only at their own paths, with ``/root`` made traversable for that
interpreter (on Gradescope it sits in ``/usr`` or ``/opt``).

The suggested ``bwrap --unshare-user --disable-userns --cap-drop ALL`` under-emulates
Docker: in a user namespace with one mapped uid and no capability, no uid switch is
possible, so a container mode that runs the student as another uid could not even be
tried.  Where this emulation differs from Docker: bubblewrap always sets
``no_new_privs`` (Docker does not by default; setuid programs matter to neither the grader
nor its tests), and only the namespace and mount part of Docker's seccomp profile is
reproduced (its bans on ``keyctl``, ``bpf``, ``perf_event_open``... are not).
"""

from __future__ import annotations

import os
import platform
import shutil
import struct
import subprocess
import sys
import sysconfig
from pathlib import Path

#: Docker's default capabilities (moby's ``oci/caps/defaults.go``).
DOCKER_CAPS = ("CAP_CHOWN", "CAP_DAC_OVERRIDE", "CAP_FSETID", "CAP_FOWNER", "CAP_MKNOD",
               "CAP_NET_RAW", "CAP_SETGID", "CAP_SETUID", "CAP_SETFCAP", "CAP_SETPCAP",
               "CAP_NET_BIND_SERVICE", "CAP_SYS_CHROOT", "CAP_KILL", "CAP_AUDIT_WRITE")

# classic BPF, as the kernel's seccomp reads it (linux/filter.h, linux/seccomp.h)
BPF_LD_W_ABS, BPF_JEQ_K, BPF_JSET_K, BPF_RET_K = 0x20, 0x15, 0x45, 0x06
SECCOMP_RET_ALLOW, SECCOMP_RET_ERRNO = 0x7FFF0000, 0x00050000
EPERM, ENOSYS = 1, 38
AUDIT_ARCH_X86_64 = 0xC000003E
NR = {"clone": 56, "mount": 165, "unshare": 272, "setns": 308, "clone3": 435}
#: CLONE_NEWNS, CLONE_NEWCGROUP, CLONE_NEWUTS, CLONE_NEWIPC, CLONE_NEWUSER, CLONE_NEWPID,
#: CLONE_NEWNET, CLONE_NEWTIME
CLONE_NAMESPACES = 0x00020000 | 0x02000000 | 0x04000000 | 0x08000000 | 0x10000000 \
    | 0x20000000 | 0x40000000 | 0x00000080


def supported() -> str | None:
    """None if the emulation can run here, else why not."""
    if platform.machine() != "x86_64":
        return "the seccomp filter is written for x86_64"
    if os.geteuid() != 0:
        return "the emulated container needs the host's root"
    if shutil.which("bwrap") is None:
        return "bubblewrap is missing"
    if shutil.which("setpriv") is None:
        return "util-linux's setpriv is missing"
    return None


def seccomp_program() -> bytes:
    """The filter: namespaces and mounts refused as Docker's default profile refuses them.

    ``seccomp_data``: ``nr`` at offset 0, ``arch`` at 4, ``args[0]`` at 16 (its low 32
    bits on little-endian x86_64, where every clone flag lives)."""
    def stmt(code, k):
        return (code, 0, 0, k)

    def jump(code, k, jt, jf):
        return (code, jt, jf, k)

    allow = stmt(BPF_RET_K, SECCOMP_RET_ALLOW)
    eperm = stmt(BPF_RET_K, SECCOMP_RET_ERRNO | EPERM)
    enosys = stmt(BPF_RET_K, SECCOMP_RET_ERRNO | ENOSYS)
    prog = [
        stmt(BPF_LD_W_ABS, 4),                                  # 0: arch
        jump(BPF_JEQ_K, AUDIT_ARCH_X86_64, 1, 0),               # 1
        eperm,                                                  # 2: another arch: refuse
        stmt(BPF_LD_W_ABS, 0),                                  # 3: syscall number
        jump(BPF_JEQ_K, NR["unshare"], 7, 0),                   # 4 -> 12
        jump(BPF_JEQ_K, NR["setns"], 6, 0),                     # 5 -> 12
        jump(BPF_JEQ_K, NR["mount"], 5, 0),                     # 6 -> 12
        jump(BPF_JEQ_K, NR["clone3"], 6, 0),                    # 7 -> 14
        jump(BPF_JEQ_K, NR["clone"], 1, 0),                     # 8 -> 10
        allow,                                                  # 9
        stmt(BPF_LD_W_ABS, 16),                                 # 10: clone's flags
        jump(BPF_JSET_K, CLONE_NAMESPACES, 0, 1),               # 11: any namespace -> 12
        eperm,                                                  # 12
        allow,                                                  # 13
        enosys,                                                 # 14
    ]
    return b"".join(struct.pack("<HBBI", *ins) for ins in prog)


def _parents_of(p: Path) -> list[Path]:
    return [q for q in reversed(p.parents) if str(q) != "/"]


def command(argv: list[str], autograder: Path, seccomp_fd: int,
            extra_ro: tuple[Path, ...] = ()) -> list[str]:
    """The outer bubblewrap command running ``argv`` in the emulated container."""
    venv = Path(sys.prefix)
    base = Path(os.path.realpath(sys.base_prefix))
    cmd = ["bwrap", "--unshare-pid", "--unshare-ipc", "--unshare-uts", "--die-with-parent",
           "--ro-bind", "/usr", "/usr", "--ro-bind", "/etc", "/etc"]
    for link in ("bin", "lib", "lib64", "sbin"):
        target = os.path.realpath("/" + link)
        if target.startswith("/usr/"):
            cmd += ["--symlink", target.lstrip("/"), "/" + link]
    cmd += ["--dev", "/dev", "--proc", "/proc", "--tmpfs", "/tmp", "--perms", "0755",
            "--dir", "/root"]
    made: set[Path] = set()
    for src in (base, venv, *extra_ro):
        if str(src).startswith("/usr/"):
            continue
        for q in _parents_of(src):
            if q not in made and q != Path("/root"):
                cmd += ["--perms", "0755", "--dir", str(q)]
                made.add(q)
        cmd += ["--ro-bind", str(src), str(src)]
    cmd += ["--bind", str(autograder), "/autograder", "--chdir", "/autograder",
            "--cap-drop", "ALL"]
    for cap in DOCKER_CAPS:
        cmd += ["--cap-add", cap]
    # bubblewrap sets the effective, permitted and ambient sets; the bounding set, as
    # Docker leaves it, is util-linux's setpriv's to cut (it holds CAP_SETPCAP for that)
    bounding = ",".join(["-all"] + ["+" + c.removeprefix("CAP_").lower() for c in DOCKER_CAPS])
    cmd += ["--seccomp", str(seccomp_fd), "--", "setpriv", "--bounding-set", bounding, "--",
            *argv]
    return cmd


def run(argv: list[str], autograder: Path, env: dict[str, str], timeout: float = 300,
        extra_ro: tuple[Path, ...] = ()) -> subprocess.CompletedProcess:
    """Run ``argv`` in the emulated container (its output captured, as text)."""
    r, w = os.pipe()
    prog = seccomp_program()
    os.write(w, prog)                      # 15 instructions: far below a pipe's buffer
    os.close(w)
    try:
        return subprocess.run(command(argv, autograder, r, extra_ro), env=env,
                              pass_fds=(r,), capture_output=True, text=True, timeout=timeout)
    finally:
        os.close(r)


STDLIB = Path(sysconfig.get_paths()["stdlib"])
