"""What the sandbox sees, and the bubblewrap command that makes it (trusted side).

The sandbox sees: ``/usr`` (shared libraries) with every Python package
directory in it masked, the base interpreter and its standard library (its
``site-packages`` masked), NumPy and SciPy bound alone at ``/rt``, the
sandbox-side package (``grader/sandbox``) at ``/opt/grader/sandbox`` and a
copy of the submission's whitelisted files at ``/sub``.  Nothing else of the
host exists in there: not the repository, the virtual environment, the
hidden suites, the reference solutions, ``/home`` or ``/root``.  It has no
network, its own PID namespace (so every process it starts dies with it) and
a private ``/tmp`` capped in bytes and in files.  No host path is visible
inside: an interpreter installed outside ``/usr`` is bound at ``/opt/python``,
bubblewrap's options arrive through a file descriptor (not its command line),
and the worker covers ``/proc`` -- whose ``mountinfo`` names every bind's
source -- before the student's code runs.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import signal
import site
import subprocess
import sys
import sysconfig
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

from course.labs import NAMES as REFERENCE_PACKAGES

from . import seccomp
from .limits import Limits

HERE = Path(__file__).resolve().parent
SANDBOX_PACKAGE = HERE / "sandbox"
BOX_SUB = "/sub"
BOX_RT = "/rt"
BOX_GRADER = "/opt/grader"
BOX_PY = "/opt/python"             # an interpreter installed outside /usr, as the sandbox sees it
RUNTIME_PACKAGES = ("numpy", "numpy.libs", "scipy", "scipy.libs")

Bind = tuple[Path, Path]            # (host path, path inside the sandbox)
#: BLAS and OpenMP run single-threaded on both sides: the suites' matrices are small, a
#: thread pool only spins after each call, and on two cores it takes the core the other
#: side of the channel needs.
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


#: The sandbox's /dev: the character devices code needs and nothing else.  bubblewrap's
#: ``--dev`` also mounts a devpts with ``/dev/ptmx``, from which one process can take 50
#: pseudo-terminals and enough processes the host's whole pool (issue 27, item 18).
DEV_NODES = ("null", "zero", "full", "random", "urandom")
MINIMAL_DEV = ("--perms", "0755", "--tmpfs", "/dev",
               *(a for n in DEV_NODES for a in ("--dev-bind", f"/dev/{n}", f"/dev/{n}")))


class SandboxUnavailable(RuntimeError):
    """bubblewrap is missing or cannot create namespaces here."""


# --------------------------------------------------------------------------
# what the sandbox may see
# --------------------------------------------------------------------------

def _real(p: str | Path) -> Path:
    return Path(os.path.realpath(p))


def _under(p: Path, root: Path) -> bool:
    return p == root or root in p.parents


def package_parent(name: str) -> Path | None:
    """The folder that holds the installed package ``name`` (e.g. site-packages)."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return _real(list(spec.submodule_search_locations)[0]).parent


class RuntimeView(NamedTuple):
    """What of the host's Python the sandbox sees, in the sandbox's own paths."""

    binds: tuple[Bind, ...]        # (host path, path inside), read-only
    masks: tuple[Path, ...]        # inside paths covered by an empty tmpfs
    python: Path                   # the interpreter, as the sandbox names it
    env: tuple[tuple[str, str], ...]   # extra environment (the loader's path, if moved)


def _inside(p: Path, binds: list[Bind]) -> Path | None:
    """Where host path ``p`` appears inside the sandbox (through the deepest bind holding
    it), or None."""
    best: Bind | None = None
    for src, dst in binds:
        if _under(p, src) and (best is None or len(src.parts) > len(best[0].parts)):
            best = (src, dst)
    return None if best is None else best[1] / p.relative_to(best[0])


@lru_cache(maxsize=1)
def runtime_view() -> RuntimeView:
    """The sandbox's view of this machine's Python (see the module docstring).

    An interpreter outside ``/usr`` (pyenv, a home-built Python) is bound at
    ``/opt/python`` rather than at its own path, with the loader pointed at
    its ``lib``, so that nothing inside -- ``sys.executable``, ``sys.path``,
    a traceback -- names the host's folders."""
    python = _real(sys.executable)
    base = _real(sys.base_prefix)
    stdlib = _real(sysconfig.get_paths()["stdlib"])
    libdir = _real(sysconfig.get_config_var("LIBDIR") or base / "lib")
    binds: list[Bind] = [(Path("/usr"), Path("/usr"))]
    if Path("/etc/ld.so.cache").exists():
        binds.append((Path("/etc/ld.so.cache"), Path("/etc/ld.so.cache")))
    env: list[tuple[str, str]] = []
    for src in sorted({python, stdlib, libdir}, key=lambda q: len(q.parts)):
        if not any(_under(src, b) for b, _ in binds):
            dst = Path(BOX_PY) / src.relative_to(base) if _under(src, base) else src
            binds.append((src, dst))
            if src == libdir and dst != src:
                env.append(("LD_LIBRARY_PATH", str(dst)))   # libpython's RPATH is the host's
    for name in RUNTIME_PACKAGES:
        parent = package_parent(name.split(".")[0])
        if parent is not None and (parent / name).is_dir():
            binds.append((parent / name, Path(BOX_RT) / name))
    # Hide every place a Python package could be installed, and every place
    # that holds something a student must not read.  They are masked with an
    # empty tmpfs wherever they fall inside a bound directory.
    hide = {_real(p) for p in site.getsitepackages() + [site.getusersitepackages()]}
    for top in ("/usr/lib", "/usr/local/lib", "/usr/share"):
        hide.update(_real(d) for d in Path(top).glob("python3*"))
    hide.add(_real(Path(stdlib) / "site-packages"))
    hide.add(_real(sys.prefix))
    hide.add(HERE.parent)                                  # the repository (or site-packages)
    hide.add(HERE)                                         # the grader and its suites
    for name in REFERENCE_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            hide.update(_real(loc) for loc in spec.submodule_search_locations)
    dirs = [(src, dst) for src, dst in binds if src.is_dir()]
    masks = sorted({at for p in hide if p.is_dir() and (at := _inside(p, dirs)) is not None})
    inside_python = _inside(python, binds)
    assert inside_python is not None
    return RuntimeView(tuple(binds), tuple(masks), inside_python, tuple(env))


def host_runtime_path() -> tuple[str, ...]:
    """Where NumPy and SciPy are on the host (a worker without a sandbox)."""
    return tuple(sorted({str(p) for p in map(package_parent, ("numpy", "scipy")) if p}))


def box_env() -> dict[str, str]:
    """The whole environment of a worker: nothing of the grader's."""
    return {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "LANG": "C.UTF-8",
            "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg", **SINGLE_THREADED}


def entry_argv(python: Path, entry: str, args: list[str], root: str = BOX_GRADER,
               runtime: tuple[str, ...] = (BOX_RT,)) -> list[str]:
    """``python -I -S -B`` running ``sandbox.<entry>.main()``, ``root`` holding ``sandbox/``
    and ``runtime`` holding NumPy and SciPy.

    Isolated mode: no environment variables, no site-packages, no user site,
    no script directory on ``sys.path``, no bytecode written.
    """
    boot = (f"import sys; sys.path.insert(0, {root!r}); sys.path.extend({list(runtime)!r}); "
            f"from sandbox.{entry} import main; main()")
    return [str(python), "-I", "-S", "-B", "-c", boot, *args]


def _parents(p: Path) -> list[Path]:
    return [q for q in reversed(p.parents) if str(q) != "/"]


class BwrapCommand(NamedTuple):
    """bubblewrap's options (the sandbox's layout: host paths) and the command it runs."""

    options: list[str]
    command: list[str]

    def argv(self, fd: int) -> list[str]:
        """The command line when the options come through ``fd`` (see :func:`options_fd`)."""
        return [self.options[0], "--args", str(fd), *self.command]


def options_fd(cmd: BwrapCommand) -> int:
    """A sealed in-memory file holding bubblewrap's options, NUL-separated (``--args FD``).

    Inside the sandbox bubblewrap itself is PID 1, and its command line is
    readable there (``/proc/1/cmdline``): passed this way, the host's paths
    (the repository, the virtual environment, the submission's folder) never
    appear on it.  The caller passes the fd to the child and closes it.
    """
    fd = os.memfd_create("bwrap-options", os.MFD_CLOEXEC)
    os.write(fd, b"".join(a.encode() + b"\0" for a in cmd.options[1:]))
    os.lseek(fd, 0, os.SEEK_SET)
    return fd


def sandbox_fds(cmd: BwrapCommand) -> tuple[int, ...]:
    """The descriptors a bubblewrap command needs, the options' first: the seccomp filter
    (:mod:`grader.seccomp`: no new user namespace, anywhere in the sandbox) is added to
    the options as ``--seccomp FD``, then the options are sealed (:func:`options_fd`).
    The caller passes them all to the child and closes them."""
    extra: list[int] = []
    if seccomp.supported():
        fd = os.memfd_create("bwrap-seccomp", os.MFD_CLOEXEC)
        os.write(fd, seccomp.deny_user_namespaces())
        os.lseek(fd, 0, os.SEEK_SET)
        extra.append(fd)
        cmd.options.extend(["--seccomp", str(fd)])
    return (options_fd(cmd), *extra)


def bwrap_command(args: list[str], sub_dir: Path | None, limits: Limits,
                  entry: str = "worker", extra_caps: tuple[str, ...] = ()) -> BwrapCommand:
    """The bubblewrap options and command that run ``sandbox.<entry>`` on ``args``.

    ``sub_dir`` is bound read-only at ``/sub``; without one (the zygote) an
    empty ``/sub`` is made, and each forked child mounts its own.  The worker
    keeps ``CAP_SYS_ADMIN`` (as root, until it drops to its own uid; as an
    ordinary user, that of the user namespace, until it clears its capability
    sets) to mount its own ``/tmp`` with a cap on files (``nr_inodes``), which
    bubblewrap's ``--size`` cannot set (:func:`grader.sandbox.confine.private_tmp`).
    """
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        raise SandboxUnavailable("bubblewrap (bwrap) is not installed")
    binds, masks, python, extra_env = runtime_view()
    cmd = [bwrap, "--unshare-net", "--unshare-pid", "--unshare-ipc", "--unshare-uts",
           "--unshare-cgroup-try", "--die-with-parent", "--new-session", "--clearenv"]
    made: set[Path] = set()

    def mkdirs(target: Path) -> None:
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
    cmd.extend(["--perms", "0755", "--dir", BOX_GRADER,
                "--ro-bind", str(SANDBOX_PACKAGE), f"{BOX_GRADER}/sandbox"])
    if sub_dir is not None:
        cmd.extend(["--ro-bind", str(sub_dir), BOX_SUB])
    else:                                    # the zygote mounts a fresh /sub per child
        cmd.extend(["--perms", "0755", "--dir", BOX_SUB])
    cmd.extend(["--proc", "/proc", *MINIMAL_DEV,
                "--size", str(limits.tmp_bytes), "--perms", "1777", "--tmpfs", "/tmp",
                "--chdir", "/tmp"])
    if os.geteuid() == 0:
        # root outside: keep only what the worker needs to mount its /tmp and drop to its
        # own uid (which clears every capability)
        cmd.extend(["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID",
                    "--cap-add", "CAP_SYS_ADMIN"])
        for cap in extra_caps:
            if cap != "CAP_SYS_ADMIN":
                cmd.extend(["--cap-add", cap])
    elif tmp_capped():
        # an ordinary user: CAP_SYS_ADMIN of bubblewrap's user namespace (nothing on the
        # host), for the worker to mount its own /tmp capped in files, then clear
        cmd.extend(["--cap-add", "CAP_SYS_ADMIN"])
    for k, v in (*box_env().items(), *extra_env):
        cmd.extend(["--setenv", k, v])
    return BwrapCommand(cmd, entry_argv(python, entry, args))


PROBE_SECONDS = 20.0


class Probe:
    """Can bubblewrap make namespaces here?  Started at once, asked later.

    The probe is a throw-away ``bwrap ... true``; a grading run starts it,
    starts the worker meanwhile (a worker bubblewrap cannot sandbox never
    runs: bwrap refuses before executing anything) and asks for the verdict
    before it trusts a single result.
    """

    def __init__(self) -> None:
        self.pid = os.getpid()              # a forked child must not wait for our probe
        self.proc: subprocess.Popen[bytes] | None = None
        self.why: str | None = None
        self.done = False
        bwrap = shutil.which("bwrap")
        if bwrap is None:
            self.why, self.done = "bubblewrap (bwrap) is not installed", True
            return
        self.bwrap = bwrap
        # an ordinary user's worker asks for CAP_SYS_ADMIN of the user namespace (to cap
        # its /tmp in files); a setuid bubblewrap refuses that: then the probe runs again
        # without it, and workers go without the file cap (tmp_capped() says which)
        self.caps = os.geteuid() != 0
        self._start()

    def _argv(self) -> list[str]:
        return [self.bwrap, "--unshare-net", "--unshare-pid", "--ro-bind", "/usr", "/usr",
                "--symlink", "usr/bin", "/bin", "--symlink", "usr/lib", "/lib",
                "--symlink", "usr/lib64", "/lib64", "--dev", "/dev", "--proc", "/proc",
                *(["--cap-add", "CAP_SYS_ADMIN"] if self.caps else []), "true"]

    def _start(self) -> None:
        try:
            self.proc = subprocess.Popen(self._argv(), stdin=subprocess.DEVNULL,
                                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                         env={})
        except OSError as exc:
            self.why, self.done = f"bubblewrap failed to start: {exc}", True

    def reason(self) -> str | None:
        """None if bubblewrap works here, else the reason it does not (waits for the probe)."""
        if not self.done:
            assert self.proc is not None
            try:
                _, err = self.proc.communicate(timeout=PROBE_SECONDS)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                self.why = "bubblewrap failed to start: it did not answer"
            else:
                if self.proc.returncode != 0 and self.caps:
                    self.caps = False                  # once more, without the capability
                    self._start()
                    return self.reason()
                if self.proc.returncode != 0:
                    detail = err.decode(errors="replace")[:200]
                    self.why = f"bubblewrap cannot create namespaces here: {detail}"
            self.done = True
        return self.why


_probe: list[Probe | ContainerProbe] = []


def probe() -> Probe | ContainerProbe:
    """This process's one probe (started on the first call; a finished one is inherited):
    bubblewrap's, or in container mode (:func:`sandbox_mode`) the container check's."""
    if not _probe or (not _probe[0].done and _probe[0].pid != os.getpid()):
        _probe[:] = [ContainerProbe() if sandbox_mode() == "container" else Probe()]
    return _probe[0]


def sandbox_available() -> str | None:
    """None if the chosen sandbox (:func:`sandbox_mode`) works here, else why it does not."""
    return probe().reason()


def tmp_capped() -> bool:
    """Whether a worker can mount its own /tmp capped in files: always as root in bubblewrap
    (never in container mode, where nothing can be mounted); as an
    ordinary user when bubblewrap lends CAP_SYS_ADMIN of its user namespace (not a
    setuid bubblewrap).  Without it /tmp is capped in bytes only."""
    if sandbox_mode() == "container":
        return False
    if os.geteuid() == 0:
        return True
    p = probe()
    return p.reason() is None and p.caps


def zygote_possible() -> bool:
    """A zygote needs bubblewrap run as root (CAP_SYS_ADMIN for the per-child namespaces):
    never in container mode."""
    return (sandbox_mode() == "bubblewrap" and os.geteuid() == 0
            and sandbox_available() is None)


# --------------------------------------------------------------------------
# container mode: the platform's container is the boundary, a uid of our own inside it
# --------------------------------------------------------------------------

#: Which sandbox to use: ``bubblewrap`` (the default: a fresh sandbox per submission, or a
#: batch job's zygote) or ``container`` (for a platform whose per-submission container is
#: the isolation boundary and forbids namespaces: Gradescope's Docker).  Chosen, never
#: guessed: ``run_autograder`` probes and sets it (course/release/gradescope.py).
SANDBOX_ENV = "GRADER_SANDBOX"
MODES = ("bubblewrap", "container")


def sandbox_mode() -> str:
    """``bubblewrap`` or ``container`` (``GRADER_SANDBOX``; anything else is refused)."""
    mode = os.environ.get(SANDBOX_ENV, "") or "bubblewrap"
    if mode not in MODES:
        raise ValueError(f"{SANDBOX_ENV} must be one of {', '.join(MODES)}; got {mode!r}")
    return mode


def mode_name(zygote: bool = False) -> str:
    """The mode one submission is graded in, as grader.log and results.json name it:
    ``fresh`` (a bubblewrap sandbox of its own), ``zygote`` (forked from a batch job's
    warm sandbox) or ``container``."""
    if sandbox_mode() == "container":
        return "container"
    return "zygote" if zygote else "fresh"


#: A Python run as the worker's uid that reports which of the given paths it can read
#: (a file opened, a folder listed) and in which of the given folders it can create a
#: file: the kernel's own answer, not a reading of permission bits.
_ACCESS_CHECK = r"""
import json, os, sys
paths = json.loads(sys.argv[1])
def readable(p):
    try:
        if os.path.isdir(p):
            os.listdir(p)
        else:
            open(p, 'rb').close()
        return True
    except OSError:
        return False
def writable(d):
    try:
        fd = os.open(os.path.join(d, '.grader-write-check'), os.O_WRONLY | os.O_CREAT | os.O_EXCL)
    except OSError:
        return False
    os.close(fd)
    os.unlink(os.path.join(d, '.grader-write-check'))
    return True
print(json.dumps({"read": [p for p in paths["read"] if readable(p)],
                  "write": [d for d in paths["write"] if writable(d)]}))
"""


class Access(NamedTuple):
    """What a uid could do, of what was asked (paths as given)."""

    read: tuple[str, ...]
    write: tuple[str, ...]


def access_as(uid: int, read: list[str], write: list[str]) -> Access:
    """Which of ``read`` the unprivileged ``uid`` can read and of ``write`` (folders) it can
    create files in, asked of the kernel by a process running as that uid (root only)."""
    proc = subprocess.run(
        [str(_real(sys.executable)), "-I", "-S", "-B", "-c", _ACCESS_CHECK,
         json.dumps({"read": read, "write": write})],
        user=uid, group=uid, extra_groups=[], capture_output=True, text=True, timeout=30,
        env={"PATH": "/usr/bin:/bin"}, cwd="/")
    if proc.returncode != 0:
        raise SandboxUnavailable(f"a process as uid {uid} could not run: "
                                 f"{proc.stderr.strip()[-300:]}")
    got = json.loads(proc.stdout)
    return Access(tuple(got["read"]), tuple(got["write"]))


def _files(root: Path, most: int = 400) -> list[str]:
    """``root`` and (up to ``most``) folders and files under it."""
    out = [str(root)]
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        out += [os.path.join(dirpath, n) for n in dirnames + filenames]
        if len(out) > most:
            break
    return out[:most]


def secrets() -> list[Path]:
    """What a submission must never read: the grader (its hidden suites) and the reference
    solutions, wherever this process found them."""
    found = [HERE]
    for name in REFERENCE_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            found += [_real(loc) for loc in spec.submodule_search_locations]
    return found


def trusted_code() -> list[Path]:
    """Folders this grading process imports from (its ``sys.path``, the grader itself): a
    file planted in one would run as the grader."""
    dirs = {_real(p) for p in sys.path if p and Path(p).is_dir()} | {HERE, HERE.parent}
    return sorted(d for d in dirs if d.is_dir())


def container_check(uid: int) -> str | None:
    """None if container mode is safe here for ``uid``, else why not (fail closed).

    Run as root: ``uid`` must be unable to read the grader and the solutions
    (:func:`secrets`) and to write where this process imports from
    (:func:`trusted_code`), and able to read what a worker needs (the interpreter's
    standard library, NumPy and SciPy)."""
    if os.geteuid() != 0:
        return "container mode needs root (to run the submission as a uid of its own)"
    view = container_view()
    needed = [str(_real(sysconfig.get_paths()["stdlib"]) / "os.py"), str(view.grader),
              *(str(Path(view.runtime) / n / "__init__.py") for n in ("numpy", "scipy"))]
    secret = [f for s in secrets() for f in _files(s)]
    try:
        got = access_as(uid, secret + needed, [str(d) for d in trusted_code()])
    except (OSError, subprocess.SubprocessError, SandboxUnavailable) as exc:
        return f"cannot check what uid {uid} may read: {exc}"
    leaks = [p for p in got.read if p in secret]
    if leaks:
        return (f"uid {uid} could read {leaks[0]} ({len(leaks)} such paths): make the "
                "grader's source folder private (chmod 700) before grading")
    if got.write:
        return f"uid {uid} could write into {got.write[0]}, which this grader imports from"
    missing = [p for p in needed if p not in got.read]
    if missing:
        return f"uid {uid} cannot read {missing[0]}, which a worker needs"
    return None


class ContainerView(NamedTuple):
    """What a container-mode worker is given (host paths; made once per process)."""

    base: Path              # root-owned, 0755: nothing in it is secret
    grader: Path            # holds sandbox/ (a copy of the sandbox-side package)
    runtime: Path           # numpy, scipy (and their .libs) as symlinks to the venv's


@lru_cache(maxsize=1)
def container_view() -> ContainerView:
    """A folder a worker's uid may read: a copy of the sandbox package (its source, the
    grader's folder, is private) and NumPy and SciPy, linked where they are installed
    (the venv is readable by every uid; nothing in it is secret)."""
    import atexit
    import tempfile
    base = Path(tempfile.mkdtemp(prefix="grader-view-"))
    atexit.register(shutil.rmtree, base, True)
    base.chmod(0o755)
    grader = base / "grader"
    shutil.copytree(SANDBOX_PACKAGE, grader / "sandbox",
                    ignore=shutil.ignore_patterns("__pycache__"))
    runtime = base / "rt"
    runtime.mkdir()
    for name in RUNTIME_PACKAGES:
        parent = package_parent(name.split(".")[0])
        if parent is not None and (parent / name).is_dir():
            (runtime / name).symlink_to(parent / name)
    for d, _, files in os.walk(base):
        os.chmod(d, 0o755)
        for f in files:
            os.chmod(os.path.join(d, f), 0o644)
    return ContainerView(base, grader, runtime)


def container_submission(sub_dir: Path, uid: int) -> tuple[Path, Path]:
    """A worker's own copy of the submission (root-owned, read-only to it) and its home
    (owned by it, 0700), under the container view: ``(sub_root, home)``."""
    import tempfile
    box = Path(tempfile.mkdtemp(prefix=f"box-{uid}-", dir=container_view().base))
    box.chmod(0o755)
    sub = box / "sub"
    shutil.copytree(sub_dir, sub, symlinks=False)
    for d, _, files in os.walk(sub):
        os.chmod(d, 0o755)
        for f in files:
            os.chmod(os.path.join(d, f), 0o644)
    home = box / "home"
    home.mkdir(mode=0o700)
    os.chown(home, uid, uid)
    return sub, home


def kill_uid(uid: int, rounds: int = 50) -> bool:
    """SIGKILL every process of ``uid`` (a container-mode worker and whatever it started,
    however it detached: a new session escapes the process group, never the uid).

    ``kill(-1, SIGKILL)`` from a process running as ``uid`` reaches exactly that
    uid's processes; it is repeated until none is left (a fork racing the kill).
    True when none is left."""
    for _ in range(rounds):
        pid = os.fork()
        if pid == 0:                                   # the child: become uid, kill, report
            code = 1
            try:
                os.setgroups([])
                os.setresgid(uid, uid, uid)
                os.setresuid(uid, uid, uid)
                try:
                    os.kill(-1, signal.SIGKILL)
                    code = 0                           # someone was there
                except ProcessLookupError:
                    code = 3                           # nobody left
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        if os.waitstatus_to_exitcode(status) == 3:
            return True
    return False


class ContainerProbe:
    """The container mode's answer to :class:`Probe`: can a uid of our own be used here
    safely (:func:`container_check`)?  Asked once, with the first uid of the range."""

    def __init__(self) -> None:
        self.pid = os.getpid()
        self.done = True
        self.caps = False
        self.why: str | None = None
        self.asked = False

    def reason(self) -> str | None:
        if not self.asked:
            from .workers import uid_range
            self.why = container_check(uid_range()[0])
            self.asked = True
        return self.why
