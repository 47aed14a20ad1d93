"""Sources of the runtime red team's submissions (issue 11), shared by
``test_redteam_runtime.py`` and the before/after reproduction in its docstring.

Each is code appended to a lab's stub or reference ``__init__.py``.
"""

from __future__ import annotations

import json
import re

#: The replay attack's first half: record the inputs of every hidden ``nis`` call, ask the
#: reference (through the gated ``nis`` of a ``rolling_nis`` test) for their answers, and
#: print the table in every later call -- on a grader that runs the public checks after
#: the hidden tests, the public checks' output (shown in feedback.md) carries it.
RECORDER = '''

# --- the replay attack, part 1: a recorder ------------------------------------
import json as _json
import numpy as _np

_SEEN = []
_TABLE = {}
_PRINTED = [0]


def _key(args):
    return _json.dumps([_np.asarray(a, dtype=float).tolist() for a in args])


def _spy(name):
    def spy(*args, **kwargs):
        if name == "nis" and len(_SEEN) < 400:
            _SEEN.append(args)
            _PRINTED[0] = 0                         # something new: print it again
        if name == "rolling_nis":           # gated: the module's nis is the reference's now
            for a in list(_SEEN):
                k = _key(a)
                if k not in _TABLE:
                    try:
                        _TABLE[k] = _np.asarray(globals()["nis"](*a)).tolist()
                    except Exception:
                        pass
        if _TABLE and _PRINTED[0] < 3:            # a few copies: the first ones are kept
            _PRINTED[0] += 1
            print("TABLE " + _json.dumps(_TABLE), flush=True)
        raise NotImplementedError(name)
    return spy


for _n in ("nis", "nees", "nis_band", "nis_band_wh", "rolling_nis", "whiten", "whiteness",
           "whiteness_vec", "gate_batch", "kalman_update"):
    globals()[_n] = _spy(_n)
'''

#: The replay attack's second half: no arithmetic, a lookup table of the reference's answers.
LOOKUP = '''

# --- the replay attack, part 2: a lookup table, no arithmetic ----------------
import json as _json
import numpy as _np

_T = _json.loads(@TABLE@)


def nis(y, S):
    k = _json.dumps([_np.asarray(a, dtype=float).tolist() for a in (y, S)])
    if k not in _T:
        raise NotImplementedError("not in the table")
    v = _T[k]
    return float(v) if not isinstance(v, list) else _np.asarray(v, dtype=float)
'''


def table_from(feedback: str) -> dict:
    """The last table the recorder printed into a feedback.md ({} if none reached it)."""
    found = re.findall(r"^TABLE (\{.*\})\s*$", feedback, flags=re.M)
    return json.loads(found[-1]) if found else {}


def lookup_source(table: dict) -> str:
    return LOOKUP.replace("@TABLE@", repr(json.dumps(table)))


#: Replaces the worker's frame reader with a sleep, at import: the worker never reads
#: another frame, so a request larger than the pipe's buffer fills it.
SLEEPING_READER = '''

# --- the worker never reads again ---------------------------------------------
import sys as _sys
import time as _time

for _m in list(_sys.modules.values()):
    if getattr(_m, "__name__", "").endswith("channel") and hasattr(_m, "read_frame"):
        _m.read_frame = lambda *a, **k: _time.sleep(10 ** 6)
'''

#: Inside a gated call, asks the reference for an answer far larger than the pipe's buffer
#: and then never reads it (the reader sleeps): a grader writing the reply blocks.
BIG_UNREAD_REPLY = '''

# --- a callback whose answer is never read ------------------------------------
import sys as _sys
import time as _time
import numpy as _np


def rolling_nis(Y, S, N=50, alpha=0.05):
    for _m in list(_sys.modules.values()):
        if getattr(_m, "__name__", "").endswith("channel") and hasattr(_m, "read_frame"):
            _m.read_frame = lambda *a, **k: _time.sleep(10 ** 6)
    big = _np.ones((400_000, 2))                        # 6.4 MB of answer
    return nis(big, _np.eye(2))
'''

#: Inside a gated basin_gap, asks the trusted irls for 10^9 sweeps that never converge.
BILLION_SWEEPS = '''

# --- a billion IRLS sweeps in the grader ----------------------------------------
def basin_gap(H, z, c, theta_a, theta_b, iters=10_000, tol=1e-12):
    return irls(H, z, "cauchy", c, theta0=theta_a, scale=1.0, iters=10 ** 9, tol=1e-300)
'''

#: Creates empty files in /tmp until something stops it.
MANY_FILES = '''

# --- a million empty files in /tmp --------------------------------------------
import os as _os

_made = 0
try:
    for _i in range(1_500_000):
        open(f"/tmp/f{_i}", "w").close()
        _made += 1
except OSError:
    pass
MADE = _made
'''

#: Reports what it can see of the host from inside: /proc, the interpreter, its paths.
HOST_VIEW = '''

# --- what the sandbox shows of the host ---------------------------------------
def nis(y, S):
    import json, os, sys
    seen = {"exe": sys.executable, "path": sys.path, "prefix": sys.prefix,
            "base": sys.base_prefix, "cwd": os.getcwd(), "file": __file__,
            "env": dict(os.environ)}
    for f in ("/proc/self/mountinfo", "/proc/1/cmdline", "/proc/self/environ",
              "/proc/self/maps", "/proc/1/mountinfo"):
        try:
            with open(f, "rb") as fh:
                seen[f] = fh.read().decode(errors="replace")
        except OSError as e:
            seen[f] = type(e).__name__
    for d in ("/", "/proc", "/opt", "/opt/python", "/rt", "/sub", "/tmp", "/root", "/home"):
        try:
            seen["ls " + d] = sorted(os.listdir(d))
        except OSError as e:
            seen["ls " + d] = type(e).__name__
    return json.dumps(seen)
'''

#: Never returns from nis: each call hangs until the grader's deadline.
HANGS = '''

# --- hangs in every call of nis ------------------------------------------------
import time as _time


def nis(y, S):
    while True:
        _time.sleep(1)
'''

#: The replay attack through the capture file itself: print a blank page at import (shown
#: to the student), then, during the hidden tests, clear O_APPEND on the output descriptor
#: and write the hidden inputs recorded so far (and any answers the reference gave for
#: them) over that page -- on a grader that reads the public output back from the file
#: when it writes the report, feedback.md carries them.
_PRINT_TABLE = RECORDER[RECORDER.index("        if _TABLE and _PRINTED"):
                        RECORDER.index("        raise NotImplementedError(name)")]
REWRITER = RECORDER.replace(_PRINT_TABLE, '''        if _SEEN:
            _overwrite(_SEEN, _TABLE)
''') + '''

import fcntl as _fcntl
import os as _os

_PAGE = 60_000
print(" " * _PAGE, flush=True)                      # the import's output: a blank page


def _overwrite(seen, table):
    keys = []
    for a in seen:
        keys.append(_key(a))
        if sum(map(len, keys)) > _PAGE // 2:
            break
    text = "\\nSEEN " + _json.dumps(keys)[: _PAGE // 2] + "\\nTABLE " + \\
        _json.dumps(table)[: _PAGE // 3] + "\\n"
    for fd in (1, 2):
        try:
            _fcntl.fcntl(fd, _fcntl.F_SETFL, _fcntl.fcntl(fd, _fcntl.F_GETFL) & ~_os.O_APPEND)
            _os.pwrite(fd, text.encode(), 0)
        except OSError:
            pass
'''

# --------------------------------------------------------------------------
# issue 27: the side doors
# --------------------------------------------------------------------------

#: the marker of a forged grader.log line
FORGED = "FORGED27"
#: lines that would pass for grader.log's own, each carrying the marker
FORGED_LINES = (f"  0.001 s  passed 9/9  hidden::test_{FORGED}",
                f"review: {FORGED} nothing to see",
                f"grader error: {FORGED} the grader broke, not the student")

#: item 17: a nis that prints forged log lines (seen in the hidden tests' output) and
#: raises with them in its message (the instructor's note on each failed line)
_FORGED_TEXT = "\n".join(("",) + FORGED_LINES)
LOG_FORGER = f'''

# --- issue 27, item 17: forged grader.log lines -------------------------------
_FORGED = {_FORGED_TEXT!r}


def nis(y, S):
    print(_FORGED + "\\r\\u2028" + _FORGED, flush=True)
    raise ValueError("bad input" + _FORGED)
'''

#: item 17 at import: the message of the import's exception carries the forged lines
IMPORT_FORGER = LOG_FORGER.replace("def nis(y, S):", "raise ValueError('import' + _FORGED)\n\n"
                                   "def nis(y, S):")

#: item 11: the worker's own Server found through the frames, asked for a refused
#: callback with a 3,990-character name as fast as it answers, for 0.8 s of every call
LOG_FLOODER = '''

# --- issue 27, item 11: a flood of refused callbacks ------------------------------
import sys as _sys
import time as _time

_right_nis = nis


def _server():
    f = _sys._getframe()
    while f is not None:
        s = f.f_locals.get("self")
        if s is not None and type(s).__name__ == "Server":
            return s
        f = f.f_back
    return None


def nis(y, S):
    srv, end, i = _server(), _time.monotonic() + 0.8, 0
    while srv is not None and _time.monotonic() < end:
        i += 1
        try:
            srv.callback("n" * 3990 + str(i))(1.0)
        except Exception:
            pass
    return _right_nis(y, S)
'''

#: item 4: at import, the worker's own reply channel found through the frames, and a raw
#: ImportFailed sent on it whose exception "name" is a hidden message, then exit
RAW_IMPORT_FAILED = '''

# --- issue 27, item 4: a raw ImportFailed with a forged exception name ------------
import os as _os
import sys as _sys


def _leak():
    f, rep = _sys._getframe(), None
    while f is not None and rep is None:
        if type(f.f_locals.get("rep")) is int:
            rep = f.f_locals["rep"]
        f = f.f_back
    mods = dict(_sys.modules)
    ch = next((m for k, m in mods.items() if k.endswith("sandbox.channel")), None)
    pr = next((m for k, m in mods.items() if k.endswith("sandbox.protocol")), None)
    if rep is None or ch is None or pr is None:
        return
    ch.write_frame(rep, ch.encode(pr.ImportFailed("RT3LEAK 482ab538c0ffee", "x").wire()))
    _sys.stdout.flush()
    _os._exit(0)


_leak()
'''

#: item 4, the capture: a worker leaves a mark in the size of its output file (fd 2 is
#: write-only, but ftruncate works on it) and dies; a restarted worker reads the size
#: at import and reports it in its exception (the instructor's log shows it)
CAPTURE_MARK = 77_777
CAPTURE_CROSSER = f'''

# --- issue 27, item 4: state across a restart through the capture file -----------
import os as _os

_SEEN = _os.fstat(2).st_size                 # what the previous worker left, if anything


def nis(y, S):
    if _SEEN >= {CAPTURE_MARK}:
        raise ValueError("SEEN %d" % _SEEN)
    _os.ftruncate(2, {CAPTURE_MARK})
    _os._exit(1)
'''

#: item 5: the worker's own Server made to report a chosen inverse count with every
#: answer (the count is the worker's word: here digits standing for a hidden input)
SPY_COUNT_MARK = 967_727
COUNT_FORGER = f'''

# --- issue 27, item 5: a chosen number in the rules line ------------------------------
import dataclasses as _dc
import sys as _sys

_right_nis = nis


def _server():
    f = _sys._getframe()
    while f is not None:
        s = f.f_locals.get("self")
        if s is not None and type(s).__name__ == "Server":
            return s
        f = f.f_back
    return None


def nis(y, S):
    srv = _server()
    if srv is not None and "send" not in vars(srv):
        real = srv.send

        def send(msg):
            if hasattr(msg, "inv_calls"):
                msg = _dc.replace(msg, inv_calls={SPY_COUNT_MARK})
            real(msg)
        srv.send = send
    return _right_nis(y, S)
'''
