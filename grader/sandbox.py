"""Start the worker inside bubblewrap and talk to it with a deadline.

The sandbox sees: ``/usr`` (shared libraries) with every Python package
directory in it masked, the base interpreter and its standard library (its
``site-packages`` masked), NumPy and SciPy bound alone at ``/rt``, the two
worker files at ``/opt/grader`` and a copy of the submission's whitelisted
files at ``/sub``.  Nothing else of the host exists in there: not the
repository, the virtual environment, the hidden suites, the reference
solutions, ``/home`` or ``/root``.  It has no network, its own PID namespace
(so every process it starts dies with it) and a private, size-capped ``/tmp``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import select
import shutil
import signal
import site
import subprocess
import sys
import sysconfig
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from . import channel

HERE = Path(__file__).resolve().parent
BOX_SUB = "/sub"
BOX_RT = "/rt"
BOX_GRADER = "/opt/grader"
RUNTIME_PACKAGES = ("numpy", "numpy.libs", "scipy", "scipy.libs")
REFERENCE_PACKAGES = ("nis_lab", "wls_lab", "irls_lab")


class SandboxUnavailable(RuntimeError):
    """bubblewrap is missing or cannot create namespaces here."""


class WorkerDied(RuntimeError):
    """The worker exited, was killed, or broke the protocol."""


class CallTimeout(WorkerDied):
    """The worker did not answer before its deadline (and has been killed)."""


@dataclass
class Limits:
    mem_bytes: int = 2 << 30          # RLIMIT_AS: NumPy + SciPy need ~0.5 GiB of address space
    cpu_seconds: int = 60             # RLIMIT_CPU: the whole worker's life
    fsize_bytes: int = 4 << 20        # RLIMIT_FSIZE: caps the captured output file too
    nofile: int = 64
    nproc: int = 48                   # enforced once the worker has dropped to its own uid
    tmp_bytes: int = 64 << 20         # private /tmp
    call_seconds: float = 10.0        # default per-call wall timeout
    budget_seconds: float = 60.0      # wall time of all calls of one submission
    start_seconds: float = 20.0       # interpreter start + the student's imports
    output_bytes: int = 20_000        # student output kept for feedback


# --------------------------------------------------------------------------
# what the sandbox may see
# --------------------------------------------------------------------------

def _real(p) -> Path:
    return Path(os.path.realpath(p))


def _under(p: Path, root: Path) -> bool:
    return p == root or root in p.parents


@lru_cache(maxsize=1)
def runtime_view():
    """(binds, masks, python): read-only binds, dirs to hide, interpreter path."""
    python = _real(sys.executable)
    base = _real(sys.base_prefix)
    stdlib = _real(sysconfig.get_paths()["stdlib"])
    libdir = _real(sysconfig.get_config_var("LIBDIR") or base / "lib")
    binds = [(Path("/usr"), Path("/usr"))]
    if Path("/etc/ld.so.cache").exists():
        binds.append((Path("/etc/ld.so.cache"), Path("/etc/ld.so.cache")))
    for src in sorted({python, stdlib, libdir}, key=lambda q: len(q.parts)):
        if not any(_under(src, b) for b, _ in binds):
            binds.append((src, src))
    rt = []
    for name in RUNTIME_PACKAGES:
        spec = importlib.util.find_spec(name.split(".")[0])
        if spec is None or not spec.submodule_search_locations:
            continue
        pkg = _real(list(spec.submodule_search_locations)[0])
        src = pkg.parent / name
        if src.is_dir():
            rt.append((src, Path(BOX_RT) / name))
    binds += rt
    # Hide every place a Python package could be installed, and every place
    # that holds something a student must not read.  They are masked with an
    # empty tmpfs wherever they fall inside a bound directory.
    hide = set()
    for p in site.getsitepackages() + [site.getusersitepackages()]:
        hide.add(_real(p))
    for top in ("/usr/lib", "/usr/local/lib", "/usr/share"):
        for d in Path(top).glob("python3*"):
            hide.add(_real(d))
    hide.add(_real(Path(stdlib) / "site-packages"))
    hide.add(_real(sys.prefix))
    hide.add(HERE.parent)                                  # the repository (or site-packages)
    hide.add(HERE)                                         # the grader and its suites
    for name in REFERENCE_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            for loc in spec.submodule_search_locations:
                hide.add(_real(loc))
    masks = sorted(p for p in hide
                   if p.is_dir() and any(_under(p, src) for src, _ in binds if src.is_dir()))
    return tuple(binds), tuple(masks), python


def _parents(p: Path):
    out = []
    for q in reversed(p.parents):
        if str(q) != "/":
            out.append(q)
    return out


def bwrap_command(python: Path, worker_argv, sub_dir: Path | None, limits: Limits,
                  entry="worker.py", extra_caps=()):
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        raise SandboxUnavailable("bubblewrap (bwrap) is not installed")
    binds, masks, _ = runtime_view()
    cmd = [bwrap, "--unshare-net", "--unshare-pid", "--unshare-ipc", "--unshare-uts",
           "--unshare-cgroup-try", "--die-with-parent", "--new-session", "--clearenv"]
    made = set()

    def mkdirs(target: Path):
        for q in _parents(target):
            if q not in made and not any(_under(q, t) for _, t in binds if t in made):
                cmd.extend(["--perms", "0755", "--dir", str(q)])
                made.add(q)

    for usr_link in ("lib", "lib64", "bin", "sbin"):
        target = os.path.realpath("/" + usr_link)
        if target.startswith("/usr/") and Path(target).exists():
            cmd.extend(["--symlink", target.lstrip("/"), "/" + usr_link])
    for src, dst in binds:
        mkdirs(dst)
        cmd.extend(["--ro-bind", str(src), str(dst)])
        made.add(dst)
    for m in masks:
        cmd.extend(["--tmpfs", str(m)])
    cmd.extend(["--perms", "0755", "--dir", BOX_GRADER])
    for f in ("worker.py", "channel.py", "zygote.py"):
        cmd.extend(["--ro-bind", str(HERE / f), f"{BOX_GRADER}/{f}"])
    if sub_dir is not None:
        cmd.extend(["--ro-bind", str(sub_dir), BOX_SUB])
    else:                                    # the zygote mounts a fresh /sub per child
        cmd.extend(["--perms", "0755", "--dir", BOX_SUB])
    cmd.extend(["--proc", "/proc", "--dev", "/dev",
                "--size", str(limits.tmp_bytes), "--perms", "1777", "--tmpfs", "/tmp",
                "--chdir", "/tmp"])
    if os.geteuid() == 0:
        # root outside: keep only what the worker needs to drop to its own uid
        cmd.extend(["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"])
        for cap in extra_caps:
            cmd.extend(["--cap-add", cap])
    for k, v in _box_env().items():
        cmd.extend(["--setenv", k, v])
    cmd.append(str(python))
    cmd.extend(["-I", "-S", "-B", f"{BOX_GRADER}/{entry}"])
    cmd.extend(worker_argv)
    return cmd


def _box_env():
    return {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "LANG": "C.UTF-8",
            "PYTHONHASHSEED": "0", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


@lru_cache(maxsize=1)
def sandbox_available():
    """None if bubblewrap works here, else the reason it does not."""
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        return "bubblewrap (bwrap) is not installed"
    try:
        r = subprocess.run([bwrap, "--unshare-net", "--unshare-pid", "--ro-bind", "/usr", "/usr",
                            "--symlink", "usr/bin", "/bin", "--symlink", "usr/lib", "/lib",
                            "--symlink", "usr/lib64", "/lib64", "--dev", "/dev",
                            "--proc", "/proc", "true"],
                           capture_output=True, timeout=20, env={})
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"bubblewrap failed to start: {exc}"
    if r.returncode != 0:
        return "bubblewrap cannot create namespaces here: " + r.stderr.decode(errors="replace")[:200]
    return None


# --------------------------------------------------------------------------
# one worker process
# --------------------------------------------------------------------------

@dataclass
class Worker:
    lab: str
    sub_dir: Path                 # holds <lab>/ (whitelisted copy)
    capture: Path                 # student stdout+stderr file
    limits: Limits = field(default_factory=Limits)
    sandboxed: bool = True
    preimport: tuple = ()         # trusted imports done before the student's (overlap)
    proc: subprocess.Popen | None = None
    hello: dict | None = None

    def start(self):
        cfg = {"mem_bytes": self.limits.mem_bytes, "cpu_seconds": self.limits.cpu_seconds,
               "fsize_bytes": self.limits.fsize_bytes, "nofile": self.limits.nofile,
               "runtime_path": [BOX_RT] if self.sandboxed else self._host_runtime(),
               "sub_root": BOX_SUB if self.sandboxed else str(self.sub_dir),
               "preimport": list(self.preimport)}
        if self.sandboxed and os.geteuid() == 0:
            cfg["uid"] = 60000 + os.getpid() % 5000
            cfg["nproc"] = self.limits.nproc
        argv = [self.lab, json.dumps(cfg)]
        out = open(self.capture, "ab")
        try:
            if self.sandboxed:
                _, _, python = runtime_view()
                cmd = bwrap_command(python, argv, self.sub_dir, self.limits)
                env, cwd = {}, None
            else:
                python = _real(sys.executable)
                cmd = [str(python), "-I", "-S", "-B", str(HERE / "worker.py")] + argv
                env, cwd = _box_env(), str(self.sub_dir)
            self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=out, env=env, cwd=cwd, close_fds=True,
                                         start_new_session=True)
        finally:
            out.close()
        self._t_start = time.monotonic()
        return self

    def _host_runtime(self):
        paths = []
        for name in ("numpy", "scipy"):
            spec = importlib.util.find_spec(name)
            if spec and spec.submodule_search_locations:
                paths.append(str(_real(list(spec.submodule_search_locations)[0]).parent))
        return sorted(set(paths))

    # -- I/O with deadlines ------------------------------------------------
    def _waiter(self, deadline):
        def wait(fd):
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CallTimeout("no answer before the deadline")
                r, _, _ = select.select([fd], [], [], min(left, 0.5))
                if r:
                    return
                if self._exited():
                    # exited: drain whatever is buffered, then EOF
                    r, _, _ = select.select([fd], [], [], 0)
                    if r:
                        return
                    raise EOFError("worker exited")
        return wait

    def _rfd(self):
        return self.proc.stdout.fileno()

    def _wfd(self):
        return self.proc.stdin.fileno()

    def _exited(self):
        return self.proc.poll() is not None

    def recv(self, deadline):
        try:
            return channel.read_frame(self._rfd(), self._waiter(deadline))
        except CallTimeout:
            self.kill()
            raise
        except (EOFError, OSError, channel.ProtocolError) as exc:
            self.kill()
            raise WorkerDied(self._death_reason(exc)) from None

    def send(self, obj):
        try:
            channel.write_frame(self._wfd(), channel.encode(obj))
        except (BrokenPipeError, OSError) as exc:
            self.kill()
            raise WorkerDied(self._death_reason(exc)) from None

    def _death_reason(self, exc):
        code = self.proc.poll() if self.proc else None
        if code is None:
            return f"broke the protocol ({type(exc).__name__})"
        if code < 0:
            try:
                return f"was killed by {signal.Signals(-code).name}"
            except ValueError:
                return f"was killed by signal {-code}"
        return f"exited with status {code}"

    def wait_hello(self):
        if self.hello is None:
            self.hello = self.recv(self._t_start + self.limits.start_seconds)
        return self.hello

    def kill(self):
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            # bwrap's own process group; --die-with-parent and the PID namespace
            # take every process the submission started down with it
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            try:
                p.kill()
            except ProcessLookupError:
                pass
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass
        for f in (p.stdin, p.stdout):
            try:
                f.close()
            except Exception:
                pass

    def close(self):
        # No goodbye: the worker holds nothing worth flushing, and SIGKILL on
        # the sandbox ends it (and anything it started) at once.
        self.kill()


# --------------------------------------------------------------------------
# a warm sandbox that forks one isolated worker per submission (batch, root)
# --------------------------------------------------------------------------

def zygote_possible():
    return os.geteuid() == 0 and sandbox_available() is None


class Zygote:
    """One long-lived sandbox per batch job; see ``grader/zygote.py`` for the child's set-up."""

    def __init__(self, limits: Limits | None = None, preimport=()):
        self.limits = limits or Limits()
        self.preimport = tuple(preimport)
        self.proc = None
        self.sock = None
        self.count = 0

    def start(self):
        import socket
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        cfg = {"runtime_path": [BOX_RT], "sub_root": BOX_SUB, "preimport": list(self.preimport)}
        _, _, python = runtime_view()
        cmd = bwrap_command(python, [json.dumps(cfg)], None, self.limits, entry="zygote.py",
                            extra_caps=("CAP_SYS_ADMIN", "CAP_KILL"))
        self.proc = subprocess.Popen(cmd, stdin=theirs.fileno(), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, env={}, close_fds=True,
                                     start_new_session=True)
        theirs.close()
        self.sock = ours
        return self

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def spawn(self, lab, cfg, capture: Path):
        """Fork a child for one submission; returns (pid, write fd, read fd)."""
        import socket
        import struct
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out = os.open(capture, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        try:
            msg = json.dumps({"op": "spawn", "lab": lab, "cfg": cfg}).encode()
            socket.send_fds(self.sock, [msg], [req_r, rep_w, out])
            self.sock.settimeout(self.limits.start_seconds)
            reply = self.sock.recv(4)
            self.sock.settimeout(None)
            if len(reply) != 4:
                raise WorkerDied("the zygote did not answer")
            (pid,) = struct.unpack(">i", reply)
        except (OSError, socket.timeout) as exc:
            for fd in (req_w, rep_r):
                os.close(fd)
            raise WorkerDied(f"the zygote failed ({type(exc).__name__})") from None
        finally:
            for fd in (req_r, rep_w, out):
                os.close(fd)
        return pid, req_w, rep_r

    def kill_child(self, pid):
        import socket
        try:
            socket.send_fds(self.sock, [json.dumps({"op": "kill", "pid": pid}).encode()], [])
            self.sock.settimeout(5)
            self.sock.recv(4)
            self.sock.settimeout(None)
        except OSError:
            self.close()                         # a zygote that cannot kill is not kept

    def close(self):
        if self.sock is not None:
            self.sock.close()
            self.sock = None
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            self.proc.wait(timeout=5)


@dataclass
class ZygoteWorker(Worker):
    """A worker forked by a :class:`Zygote`: same channel, its own namespaces."""

    zygote: Zygote | None = None
    pid: int | None = None
    rfd: int | None = None
    wfd: int | None = None
    dead: bool = False

    def start(self):
        z = self.zygote
        z.count += 1
        cfg = {"mem_bytes": self.limits.mem_bytes, "cpu_seconds": self.limits.cpu_seconds,
               "fsize_bytes": self.limits.fsize_bytes, "nofile": self.limits.nofile,
               "nproc": self.limits.nproc, "tmp_bytes": self.limits.tmp_bytes,
               "runtime_path": [BOX_RT], "sub_root": BOX_SUB, "preimport": [],
               "uid": 60000 + (os.getpid() * 7 + z.count) % 5000}
        self._t_start = time.monotonic()
        self.pid, self.wfd, self.rfd = z.spawn(self.lab, cfg, self.capture)
        import numpy as np
        files = {}
        for path in sorted(Path(self.sub_dir).rglob("*.py")):
            rel = path.relative_to(self.sub_dir).as_posix()
            files[rel] = np.frombuffer(path.read_bytes(), dtype=np.uint8)
        self.send({"files": files})
        return self

    def _rfd(self):
        return self.rfd

    def _wfd(self):
        return self.wfd

    def _exited(self):
        return self.dead

    def _death_reason(self, exc):
        return "exited or was killed"

    def kill(self):
        if self.pid is not None and not self.dead:
            self.dead = True
            if self.zygote is not None and self.zygote.alive():
                self.zygote.kill_child(self.pid)
        for fd in (self.rfd, self.wfd):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.rfd = self.wfd = None
