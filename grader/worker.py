"""The sandboxed side: import a student's package and answer calls as data.

Started inside the sandbox as ``python -I -S -B worker.py LAB CONFIG_JSON``
with the channel on stdin (requests) and stdout (replies).  Everything in
this file runs *before* the student's code is imported, so the limits it sets
and the spy it installs are in place when that code first runs.  None of it is
a security boundary -- the sandbox and the trusted side's checks are -- the
limits only make hostile code fail fast and the spy makes honest mistakes
visible.

Imports: standard library, NumPy and ``channel`` (copied beside this file).
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import time

def _drop_privileges(cfg):
    """As root inside bubblewrap we hold only CAP_SETUID/CAP_SETGID: use them once."""
    uid = cfg.get("uid")
    if uid is None or os.getuid() != 0:
        return
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)        # clears every capability (no KEEP_CAPS)
    if os.getuid() == 0:
        raise SystemExit("could not drop root")


def _no_new_privs():
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(38, 1, 0, 0, 0)     # PR_SET_NO_NEW_PRIVS: no setuid binaries
    except Exception:
        pass


def _limits(cfg):
    def cap(which, value):
        if value is None:
            return
        soft, hard = resource.getrlimit(which)
        value = int(value)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(which, (value, value if which != resource.RLIMIT_CPU else value + 2))

    cap(resource.RLIMIT_AS, cfg.get("mem_bytes"))
    cap(resource.RLIMIT_CPU, cfg.get("cpu_seconds"))
    cap(resource.RLIMIT_FSIZE, cfg.get("fsize_bytes"))
    cap(resource.RLIMIT_NOFILE, cfg.get("nofile"))
    cap(resource.RLIMIT_CORE, 0)
    cap(resource.RLIMIT_NPROC, cfg.get("nproc"))
    # a full output file should raise OSError(EFBIG) in print(), not kill us
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


# --------------------------------------------------------------------------
# the inverse spy (reporting only; the AST pass on the trusted side is primary)
# --------------------------------------------------------------------------

INV_CALLS = [0]
_SPIED = {"numpy.linalg": ("inv", "pinv"), "numpy.linalg._linalg": ("inv", "pinv"),
          "scipy.linalg": ("inv", "pinv", "pinvh"),
          "scipy.linalg._basic": ("inv", "pinv", "pinvh")}


def _from_student(frame, sub_root):
    """True when the nearest caller outside numpy/scipy is the student's code."""
    while frame is not None:
        fname = frame.f_code.co_filename
        if fname.startswith(sub_root):
            return True
        if "/numpy/" not in fname and "/scipy/" not in fname:
            return False
        frame = frame.f_back
    return False


def _wrap(fn, sub_root):
    if getattr(fn, "_grader_spy", False):
        return fn

    def spy(*a, **k):
        if _from_student(sys._getframe(1), sub_root):
            INV_CALLS[0] += 1
        return fn(*a, **k)

    spy._grader_spy = True
    spy.__name__ = getattr(fn, "__name__", "spy")
    spy.__doc__ = getattr(fn, "__doc__", None)
    return spy


def _install_spy(sub_root):
    def patch(modname):
        mod = sys.modules.get(modname)
        if mod is None:
            return
        for name in _SPIED[modname]:
            if hasattr(mod, name):
                setattr(mod, name, _wrap(getattr(mod, name), sub_root))

    patch("numpy.linalg")
    patch("numpy.linalg._linalg")

    import importlib.abc
    import importlib.machinery

    class SciPyHook(importlib.abc.MetaPathFinder):
        """Wrap scipy.linalg's inverses the moment SciPy is imported."""

        def find_spec(self, name, path, target=None):
            if name not in ("scipy.linalg", "scipy.linalg._basic"):
                return None
            spec = importlib.machinery.PathFinder.find_spec(name, path)
            if spec is None or spec.loader is None:
                return spec
            loader = spec.loader
            original = loader.exec_module

            def exec_module(module, _orig=original, _name=name):
                _orig(module)
                patch(_name)
                if _name == "scipy.linalg":
                    patch("scipy.linalg._basic")

            loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, SciPyHook())


# --------------------------------------------------------------------------
# serving calls
# --------------------------------------------------------------------------

WHITELIST_EXC = ["LinAlgError", "ValueError", "TypeError", "IndexError", "KeyError",
                 "ZeroDivisionError", "FloatingPointError", "OverflowError",
                 "ArithmeticError", "NotImplementedError", "RecursionError",
                 "MemoryError", "AssertionError", "AttributeError", "RuntimeError",
                 "SystemExit", "KeyboardInterrupt", "Exception"]


def _exc_name(exc, np):
    known = {"LinAlgError": np.linalg.LinAlgError}
    for name in WHITELIST_EXC:
        cls = known.get(name) or getattr(__import__("builtins"), name, None)
        if cls is not None and isinstance(exc, cls):
            return name
    return "BaseException"


def prepare(cfg):
    """Trusted start-up shared by both modes: paths, NumPy, the spy, pre-imports."""
    sys.setrecursionlimit(3000)
    here = os.path.dirname(os.path.abspath(__file__))
    if here not in sys.path:
        sys.path.insert(0, here)
    for p in cfg.get("runtime_path", []):
        if p not in sys.path:
            sys.path.append(p)
    import numpy  # noqa: F401
    import channel  # noqa: F401
    _install_spy(cfg["sub_root"])
    for mod in cfg.get("preimport", []):
        try:
            __import__(mod)
        except Exception:
            pass


def main():
    """One sandbox per submission: bubblewrap started this interpreter for it."""
    lab, cfg_json = sys.argv[1], sys.argv[2]
    cfg = json.loads(cfg_json)
    _drop_privileges(cfg)
    _no_new_privs()
    _limits(cfg)
    prepare(cfg)
    # The channel arrives on stdin/stdout.  Keep private copies and give the
    # student's code an empty stdin and a stdout that lands in the capture
    # file (fd 2), so a print() can never be mistaken for a reply.
    req = os.dup(0)
    rep = os.dup(1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    os.dup2(2, 1)
    serve(lab, cfg, req, rep)


def serve(lab, cfg, req, rep):
    """Import the student's package and answer calls until the channel closes."""
    import numpy as np
    import channel

    sub_root = cfg["sub_root"]

    def send(obj):
        try:
            data = channel.encode(obj)
        except Exception as exc:            # unencodable answer: say so, as data
            data = channel.encode({"ok": False, "error": "unencodable",
                                   "detail": f"{type(exc).__name__}: {exc}"[:300]})
        channel.write_frame(rep, data)

    sys.path.insert(0, sub_root)
    t0 = time.perf_counter()
    try:
        import importlib
        module = importlib.import_module(lab)
    except BaseException as exc:           # SystemExit and KeyboardInterrupt too
        send({"op": "hello", "ok": False, "exc": _exc_name(exc, np),
              "msg": str(exc)[:500]})
        return
    names = [n for n in dir(module) if not n.startswith("_") and callable(getattr(module, n, None))]
    constants = {}
    for n in dir(module):                 # public data the package exports (e.g. an index)
        v = getattr(module, n, None)
        if not n.startswith("_") and isinstance(v, (bool, int, float, str)):
            constants[n] = v
    send({"op": "hello", "ok": True, "functions": names, "constants": constants,
          "inv_calls": INV_CALLS[0], "import_seconds": time.perf_counter() - t0})

    def own_modules():
        return [m for k, m in list(sys.modules.items())
                if m is not None and (k == lab or k.startswith(lab + "."))]

    def find_own(name):
        for m in own_modules():
            if name in vars(m):
                return vars(m)[name]
        return None

    def patch_all(name, stub):
        """Rebind every reference the student's modules hold to their ``name``:
        module globals (so ``from .kernels import huber_weight`` elsewhere is
        patched too) and entries of module-level dicts of functions or of
        tuples of them (a kernel table).  Returns the undo list."""
        original = find_own(name)
        undo = []

        def swap(container, key, old_value, new_value):
            undo.append((container, key, old_value))
            container[key] = new_value

        for m in own_modules():
            g = vars(m)
            for attr, val in list(g.items()):
                if original is not None and val is original:
                    swap(g, attr, val, stub)
                elif isinstance(val, dict) and original is not None:
                    for k, t in list(val.items()):
                        if t is original:
                            swap(val, k, t, stub)
                        elif isinstance(t, tuple) and any(e is original for e in t):
                            swap(val, k, t, tuple(stub if e is original else e for e in t))
        if original is None:
            swap(vars(module), name, None, stub)
        return undo

    def callback(name):
        """A stand-in for ``name`` that asks the trusted side for the reference value."""
        def ref_function(*args, **kwargs):
            send({"op": "callback", "fn": name, "args": list(args), "kwargs": kwargs})
            reply = channel.read_frame(req)
            if reply.get("ok"):
                return reply.get("value")
            exc = reply.get("exc", "ValueError")
            if exc == "LinAlgError":
                raise np.linalg.LinAlgError(reply.get("msg", ""))
            cls = getattr(__import__("builtins"), exc, ValueError)
            if not (isinstance(cls, type) and issubclass(cls, Exception)):
                cls = ValueError
            raise cls(reply.get("msg", ""))
        ref_function.__name__ = name
        return ref_function

    def resolve(v):
        if isinstance(v, dict) and len(v) == 1:
            if "__ref__" in v:
                return callback(v["__ref__"])
            if "__student__" in v:
                return getattr(module, v["__student__"])
        if isinstance(v, list):
            return [resolve(x) for x in v]
        if isinstance(v, tuple):
            return tuple(resolve(x) for x in v)
        return v

    while True:
        try:
            msg = channel.read_frame(req)
        except EOFError:
            return
        op = msg.get("op")
        if op == "bye":
            return
        if op != "call":
            send({"ok": False, "error": "unknown op"})
            continue
        fn = getattr(module, msg["fn"], None)
        if not callable(fn):
            send({"ok": False, "error": "missing", "detail": msg["fn"]})
            continue
        saved = []
        for name in msg.get("patch", []):     # dependency gating: reference by callback
            saved += patch_all(name, callback(name))
        args = [resolve(a) for a in msg.get("args", [])]
        kwargs = {k: resolve(v) for k, v in msg.get("kwargs", {}).items()}
        before = INV_CALLS[0]
        try:
            value = fn(*args, **kwargs)
            reply = {"ok": True, "value": value}
        except BaseException as exc:
            reply = {"ok": False, "error": "raised", "exc": _exc_name(exc, np),
                     "msg": str(exc)[:300]}
        finally:
            for container, key, old in reversed(saved):
                container[key] = old
        reply["inv_calls"] = INV_CALLS[0] - before
        sys.stdout.flush()
        sys.stderr.flush()
        send(reply)


if __name__ == "__main__":
    main()
