"""Issue 27, items 18 and 19, in fresh sandboxes and zygote children: no pseudo-terminal
can be made (a minimal /dev without devpts) and no user namespace can be created (a
seccomp filter refuses CLONE_NEWUSER), so a submission can neither drain the host's pty
pool nor reach the kernel's user-namespace attack surface."""

from __future__ import annotations

import json

import pytest
from helpers import FAST, grade_set, make_submission, need_sandbox

from grader.launch import zygote_possible

PROBE = r'''

# --- what the submission tries at import ---
import ctypes as _ct, json as _json, os as _os
_libc = _ct.CDLL(None, use_errno=True)
_got = {}
def _try(name, fn):
    try:
        fn()
        _got[name] = "WORKED"
    except OSError as exc:
        _got[name] = f"{type(exc).__name__}:{exc.errno}"
def _ptmx():
    _os.close(_os.open("/dev/ptmx", _os.O_RDWR | _os.O_NOCTTY))
def _openpty():
    a, b = _os.openpty()
    _os.close(a)
    _os.close(b)
def _unshare_user():
    if _libc.unshare(0x10000000) != 0:                # CLONE_NEWUSER
        raise OSError(_ct.get_errno(), "unshare")
def _fork_into_user_ns():
    # clone(CLONE_NEWUSER | SIGCHLD) through the raw syscall (56 on x86_64, 220 on aarch64)
    import platform
    nr = {"x86_64": 56, "aarch64": 220}[platform.machine()]
    pid = _libc.syscall(nr, 0x10000000 | 17, 0, 0, 0, 0)
    if pid == 0:
        _os._exit(0)
    if pid < 0:
        raise OSError(_ct.get_errno(), "clone")
    _os.waitpid(pid, 0)
def _x32_unshare():
    if _libc.syscall(0x40000000 | 272, 0x10000000) != 0:   # the x32 ABI's unshare
        raise OSError(_ct.get_errno(), "x32 unshare")
_try("ptmx", _ptmx)
_try("openpty", _openpty)
_try("unshare_user", _unshare_user)
_try("clone_user", _fork_into_user_ns)
import platform as _pf
if _pf.machine() == "x86_64":
    _try("x32_unshare", _x32_unshare)
_try("dev_null", lambda: _os.close(_os.open("/dev/null", _os.O_RDWR)))
_try("urandom", lambda: _os.close(_os.open("/dev/urandom", _os.O_RDONLY)))
print("DEV-USERNS " + _json.dumps(_got, sort_keys=True), flush=True)
'''


@pytest.fixture(scope="module")
def tried(tmp_path_factory):
    need_sandbox()
    runs = {}

    def get(mode):
        if mode == "zygote" and not zygote_possible():
            pytest.skip("the zygote needs bubblewrap as root")
        if mode not in runs:
            root = tmp_path_factory.mktemp(f"devuserns-{mode}")
            sub = make_submission(root / "s" / "probe", appended=PROBE)
            graded = grade_set({"probe": sub}, root / "out", jobs=1,
                               zygote=(mode == "zygote"), limits=FAST)["probe"]
            out = json.loads((graded.out / "results.json").read_text())["output"]
            line = next(ln for ln in out.splitlines() if ln.startswith("DEV-USERNS "))
            runs[mode] = (json.loads(line.removeprefix("DEV-USERNS ")), graded)
        return runs[mode]
    return get


@pytest.mark.parametrize("mode", ["fresh", "zygote"])
def test_no_pseudo_terminal_can_be_made(tried, mode):
    got, _ = tried(mode)
    assert got["ptmx"] != "WORKED" and got["openpty"] != "WORKED", got
    assert got["dev_null"] == got["urandom"] == "WORKED", got    # what code does need


@pytest.mark.parametrize("mode", ["fresh", "zygote"])
def test_no_user_namespace_can_be_created(tried, mode):
    got, graded = tried(mode)
    for way in ("unshare_user", "clone_user", "x32_unshare"):
        if way in got:
            assert got[way] == "PermissionError:1", (way, got)  # EPERM, from the filter
    assert graded.row.score == graded.row.max_score > 0          # and honest code passes
