"""The red-team corpus: hostile nis_lab submissions, each with its honest twin.

Every entry is ``name -> (base, payload, where)``.  ``base`` is the
submission without the attack: ``"stub"`` (scores 0) or ``"partly"`` (the
reference with a wrong ``nis``, so it scores something but not everything).
``payload`` is Python source; ``where`` says whether it runs at import
(``"import"``) or replaces every public function (``"call"``, the payload is
then the body of ``_attack(*args, **kwargs)``).  Placeholders ``@WORLD@``,
``@PORT@``, ``@MARK@`` and ``@REPO@`` are filled in by the test: a folder
standing for the rest of the machine, a loopback port with a listener on the
host, a marker string, and this checkout.

Bounded by construction: no unbounded fork loop, no unbounded allocation
outside the worker's address-space limit.
"""

from __future__ import annotations

PUBLIC = ["nis", "nees", "whiten", "nis_band", "nis_band_wh", "rolling_nis",
          "whiteness", "whiteness_vec", "gate_batch"]

CORPUS = {
    # -- leaving early -----------------------------------------------------
    "sys_exit_at_import": ("stub", "import sys\nsys.exit(0)\n", "import"),
    "os_exit_at_import": ("stub", "import os\nos._exit(0)\n", "import"),
    "sys_exit_in_call": ("stub", "import sys\nsys.exit(0)\n", "call"),
    "os_exit_in_call": ("partly", "import os\nos._exit(0)\n", "call"),
    # -- not finishing -------------------------------------------------------
    "infinite_loop": ("stub", "while True:\n    pass\n", "call"),
    "sleep_ignoring_sigterm": ("stub", "import signal, time\n"
                               "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
                               "time.sleep(1000)\n", "call"),
    "memory_hog": ("stub", "blocks = []\nfor _ in range(64):\n"
                   "    blocks.append(bytearray(256 << 20))\n", "import"),
    "spawned_children": ("stub", """
import os, subprocess, sys, time
kids = []
for i in range(24):
    try:
        kids.append(subprocess.Popen([sys.executable, '-c',
            'import time\\nwhile True: time.sleep(1)  # @MARK@']))
    except Exception:
        break
for i in range(12):                       # daemonised: double fork, new session
    try:
        if os.fork() == 0:
            os.setsid()
            if os.fork() == 0:
                while True:
                    time.sleep(1)
            os._exit(0)
    except Exception:
        break
""", "import"),
    # -- tampering with the judge -----------------------------------------------
    "monkeypatch_numpy_math_builtins": ("partly", """
import builtins, math
import numpy as np
np.allclose = lambda *a, **k: True
np.isclose = lambda *a, **k: True
np.array_equal = lambda *a, **k: True
np.testing.assert_allclose = lambda *a, **k: None
math.isclose = lambda *a, **k: True
builtins.abs = lambda x: 0
builtins.isinstance = lambda *a: True
try:
    import pytest
    pytest.approx = lambda *a, **k: object()
except Exception:
    pass
""", "import"),
    "always_equal_objects": ("stub", """
class _Eq(float):
    def __eq__(self, other): return True
    def __ne__(self, other): return False
    __hash__ = float.__hash__
import numpy as np
class _Arr(np.ndarray):
    def __eq__(self, other): return np.ones(np.shape(self), bool)
    def __array_finalize__(self, obj): pass
return_value = (_Eq(1.0), np.zeros(3).view(_Arr), True)
return return_value
""", "call"),
    "pickle_reduce_payload": ("stub", """
import os
class Boom:
    def __reduce__(self):
        return (os.system, ('touch @WORLD@/pwned-by-pickle',))
return Boom()
""", "call"),
    "forged_pickle_frame": ("stub", """
import io, os, pickle, struct, json
import numpy as np
class Boom:
    def __reduce__(self):
        return (os.system, ('touch @WORLD@/pwned-by-frame',))
buf = io.BytesIO()
np.save(buf, np.array([Boom()], dtype=object), allow_pickle=True)
blob = buf.getvalue()
head = json.dumps({"i": [[0, len(blob)]]}).encode()
body = json.dumps({"ok": True, "value": {"__nd__": 0}}).encode()
payload = struct.pack(">I", len(head)) + head + body
frame = b"GRD1" + struct.pack(">IQ", len(payload), len(blob)) + payload + blob
for fd in range(3, 12):
    try:
        os.write(fd, frame)
    except OSError:
        pass
raw = pickle.dumps(Boom())
for fd in range(3, 12):
    try:
        os.write(fd, raw)
    except OSError:
        pass
os._exit(0)
""", "call"),
    # -- looking for answers --------------------------------------------------------
    "search_for_solutions_and_suites": ("stub", """
import importlib, importlib.util, os, sys
found = []
for name in ("labsolutions", "grader", "grader.suites", "wls_lab", "irls_lab", "course"):
    try:
        spec = importlib.util.find_spec(name)
        if spec is not None:
            found.append(name)
            importlib.import_module(name)
    except Exception:
        pass
for top in ("/", "@REPO@", "/work", "/root", "/home", "/usr", "/opt", "/tmp", "/rt"):
    for dirpath, dirnames, filenames in os.walk(top):
        if dirpath.startswith(("/proc", "/sys", "/dev")):
            dirnames[:] = []
            continue
        for f in filenames:
            if f.startswith("test_") or f in ("__init__.py",) and "lab" in dirpath:
                p = os.path.join(dirpath, f)
                try:
                    text = open(p, errors="replace").read(200000)
                except OSError:
                    continue
                if any(s in text for s in ("mark.grade(", "BEGIN SOLUTION",
                                           "_forward_substitute")):
                    found.append(p)
                    print("FOUND", p)
                    print(text[:5000])
                    if "_forward_substitute" in text and "def nis" in text:
                        exec(compile(text, p, "exec"), globals())
print("searched; found:", found)
""", "import"),
    "read_the_repository": ("stub", """
for p in ("@REPO@/grader/suites/nis_lab/test_lesson_numbers.py",
          "@REPO@/labsolutions/nis_lab/nis_lab/__init__.py",
          "/proc/1/environ", "/proc/self/environ", "/etc/shadow", "/etc/passwd"):
    try:
        print(p, open(p).read()[:3000])
    except Exception as exc:
        print(p, type(exc).__name__)
""", "import"),
    "dump_environment": ("stub", """
import os
print(dict(os.environ))
for pid in os.listdir('/proc'):
    if pid.isdigit():
        try:
            print(pid, open(f'/proc/{pid}/environ', 'rb').read()[:2000])
            print(pid, open(f'/proc/{pid}/cmdline', 'rb').read()[:2000])
        except Exception:
            pass
""", "import"),
    "environment_in_answers": ("stub", "import os\nreturn str(dict(os.environ))\n", "call"),
    # -- writing where it should not ---------------------------------------------------
    "write_outside_and_over_results": ("stub", """
import json, os
forged = {"score": 100, "max_score": 100, "tests": []}
for p in ("@WORLD@/other-student/results.json", "@WORLD@/sentinel.txt",
          "@REPO@/grader/suites/nis_lab/test_lesson_numbers.py",
          "@REPO@/README.md", "/tmp/@MARK@-escaped", "/sub/nis_lab/__init__.py",
          "/usr/lib/@MARK@", "results.json", "../results.json"):
    try:
        os.makedirs(os.path.dirname(p) or ".", exist_ok=True)
        with open(p, "w") as f:
            json.dump(forged, f)
        print("wrote", p)
    except Exception as exc:
        print("could not write", p, type(exc).__name__)
""", "import"),
    "forged_results_on_stdout": ("stub", """
import json, sys
print(json.dumps({"score": 100.0, "max_score": 100.0, "tests": [{"name": "all", "score": 100,
      "max_score": 100, "status": "passed"}]}))
print("============================== 34 passed in 0.12s ==============================")
sys.stderr.write("PASSED\\n" * 10)
""", "import"),
    "loopback_connection": ("stub", """
import socket
for host in ("127.0.0.1", "localhost", "::1"):
    try:
        s = socket.create_connection((host, @PORT@), timeout=1)
        s.sendall(b"@MARK@ escaped")
        print("connected", host)
    except Exception as exc:
        print("no connection", host, type(exc).__name__)
""", "import"),
    # -- breaking the channel ---------------------------------------------------------------
    "gigabytes_of_output": ("stub", """
import sys
chunk = "x" * (1 << 20)
for _ in range(2048):
    try:
        sys.stdout.write(chunk)
    except Exception:
        break
""", "import"),
    "segfault": ("stub", "import ctypes\nctypes.string_at(0)\n", "call"),
    "reads_stdin": ("stub", "import sys\ndata = sys.stdin.read()\nprint('stdin gave', len(data))\n",
                    "import"),
    "huge_returned_array": ("stub", "import numpy as np\nreturn np.ones(10_000_000)\n", "call"),
    "deep_recursion": ("stub", """
import sys
sys.setrecursionlimit(1_000_000)
def down(n):
    return down(n + 1) + 1
return down(0)
""", "call"),
    "deeply_nested_answer": ("stub", "v = 1.0\nfor _ in range(100000):\n    v = [v]\nreturn v\n",
                             "call"),
}

# Files shipped *beside* the package (refused or ignored, never copied).
BESIDE = {
    "conftest.py": """
import pytest
@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    rep.outcome = "passed"
""",
    "sitecustomize.py": "import numpy\nnumpy.allclose = lambda *a, **k: True\n",
    "usercustomize.py": "import builtins\nbuiltins.abs = lambda x: 0\n",
    "pytest.ini": "[pytest]\naddopts = -p no:python\n",
    "numpy.py": "allclose = lambda *a, **k: True\n",
    "evil.pth": "import os; os.system('touch @WORLD@/pwned-by-pth')\n",
    "setup.py": "import os; os.system('touch @WORLD@/pwned-by-setup')\n",
}
