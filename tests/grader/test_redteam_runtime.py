"""The runtime red team (issue 11): hangs, the reference as an oracle, shared seeds,
unbounded files, host paths, a batch that never finishes.

Each attack is asserted contained: it ends in bounded time, scores no more than the
harmless baseline, and leaks nothing to what the student sees (feedback.md).  The
sandbox attacks run in both sandbox modes (a fresh sandbox per submission, and a
worker forked from a warm zygote, as root).  The deadlines are the short ones of
:data:`RT` (the limits' own knobs), so the whole file stays quick.

Before this change (main at 7246b8a) the replay attack scored 11.3/70 with a
lookup table and no arithmetic against 0 for the same submission with an empty
table; the sleeping reader, the unread large callback answer and the 10^9 sweeps
blocked the grader with no end; 1.5 million empty files in /tmp were limited by
nothing but the host's memory; /proc/1/cmdline showed every host path of the
sandbox's layout; one hung job left a batch without scores.csv.
"""

from __future__ import annotations

import ast
import csv
import json
import os
import re
import sys
import threading
import time
import types
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, make_submission
from runtime_attacks import (
    BIG_UNREAD_REPLY,
    BILLION_SWEEPS,
    HANGS,
    HOST_VIEW,
    MANY_FILES,
    RECORDER,
    REWRITER,
    SLEEPING_READER,
    lookup_source,
    table_from,
)

from course.labs import lab as lab_record
from grader import intake
from grader.batch import BatchOptions, run_batch
from grader.failures import BudgetExhausted, StudentFailure, StudentRaised, StudentTimeout
from grader.gates import Gate, Refused
from grader.harness import content_digest, student_seed
from grader.limits import Limits
from grader.pipeline import Options, grade
from grader.session import Session
from grader.watchdog import Expired, deadline

#: short deadlines: every attack here ends within seconds
RT = Limits(call_seconds=1.0, budget_seconds=5.0, wall_seconds=90.0, start_seconds=60.0,
            mem_bytes=1 << 30, cpu_seconds=30, max_restarts=2, job_seconds=60.0)
#: what any attack here may take, start-up included, on a loaded two-core machine
BOUND = 20.0


def _session(tmp_path, lab, appended, mode, base="stub", ref=None, limits=RT):
    sub = make_submission(tmp_path / "sub", lab=lab, base=base, appended=appended)
    (tmp_path / "work").mkdir()
    taken = intake.take_in(sub, lab, tmp_path / "work")
    if ref is None:
        import importlib
        ref = importlib.import_module(lab)
    return Session(lab, taken.root, tmp_path / "cap.txt", ref=ref, limits=limits,
                   zygote=mode).start()


def _timed(fn, seconds=BOUND * 2):
    """``fn()`` in a thread: (its exception or value, seconds); a call still blocked after
    ``seconds`` fails the test instead of hanging the suite."""
    box: dict = {}

    def run():
        t0 = time.monotonic()
        try:
            box["value"] = fn()
        except BaseException as exc:          # noqa: BLE001 -- the outcome is the point
            box["value"] = exc
        box["seconds"] = time.monotonic() - t0

    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"the grader was still blocked after {seconds} s"
    return box["value"], box["seconds"]


# --------------------------------------------------------------------------
# 1. deadlines on every frame and every callback
# --------------------------------------------------------------------------

def test_a_worker_that_stops_reading_cannot_block_a_large_request(mode, tmp_path):
    """The worker's frame reader is a sleep: a 6 MB request fills the pipe; the write's
    deadline kills the worker and the call fails as a timeout."""
    s = _session(tmp_path, "nis_lab", SLEEPING_READER, mode, base="ref")
    try:
        big = np.ones((400_000, 2))
        got, seconds = _timed(lambda: s.call("nis", (big, np.eye(2))))
    finally:
        s.close()
    assert isinstance(got, StudentTimeout), got
    assert seconds < RT.call_seconds + 5
    assert any("timed out" in e for e in s.events)


def test_a_callback_answer_the_worker_never_reads(mode, tmp_path):
    """Inside a gated call the student's code asks for a huge answer and never reads it.
    Asked beyond the test's own sizes it is refused at once (and the call then times out,
    as the worker reads nothing more); asked on the test's own (large) input, the answer's
    write misses the call's deadline and the worker dies."""
    s = _session(tmp_path, "nis_lab", BIG_UNREAD_REPLY, mode)
    try:
        Y = np.random.default_rng(1).standard_normal((60, 2))
        got, seconds = _timed(lambda: s.call("rolling_nis", (Y, np.eye(2)), patch=("nis",)))
        # refused; the refusal is never read either (the reader sleeps): a timeout
        assert isinstance(got, StudentTimeout), got
        assert seconds < RT.call_seconds + 5
        assert any("larger than any input" in e for e in s.events)
    finally:
        s.close()


def test_a_large_answer_allowed_but_unread_hits_the_deadline(mode, tmp_path):
    """The same attack on a test that passes a large input: the callback is a fair
    question, its 3 MB answer is never read, and the call times out."""
    source = BIG_UNREAD_REPLY.replace("big = _np.ones((400_000, 2))", "big = Y")
    s = _session(tmp_path, "nis_lab", source, mode)
    try:
        Y = np.ones((400_000, 2))
        got, seconds = _timed(lambda: s.call("rolling_nis", (Y, np.eye(2)), patch=("nis",)))
    finally:
        s.close()
    assert isinstance(got, StudentTimeout), got
    assert seconds < RT.call_seconds + 5


def test_a_billion_irls_sweeps_are_refused(mode, tmp_path):
    """A gated basin_gap asks the trusted irls for 10^9 sweeps: refused before any runs."""
    s = _session(tmp_path, "irls_lab", BILLION_SWEEPS, mode)
    rng = np.random.default_rng(2)
    H = np.column_stack([np.ones(20), rng.uniform(-1, 1, 20)])
    z = H @ [1.0, 2.0] + 0.1 * rng.standard_normal(20)
    try:
        with pytest.raises(StudentRaised):                  # started and imported
            s.call("mad_sigma", (z,))
        got, seconds = _timed(lambda: s.call("basin_gap", (H, z, 0.5, np.zeros(2), np.ones(2)),
                                             patch=("irls",)))
    finally:
        s.close()
    assert isinstance(got, StudentRaised) and got.exc_name == "RuntimeError", got
    assert seconds < 5
    assert any("iterations" in e for e in s.events)


def test_a_slow_reference_callback_is_stopped_at_the_call_deadline(sandbox, tmp_path):
    """A callback within every cap that still runs long (here a reference that loops):
    the watchdog stops it at the call's deadline, the worker is killed, and the time is
    the call's (charged to the budget)."""
    def slow(y, S):
        while True:
            sum(range(1000))

    ref = types.ModuleType("nis_lab")
    ref.nis = slow
    s = _session(tmp_path, "nis_lab", "", None, base="ref", ref=ref)
    try:
        Y = np.random.default_rng(3).standard_normal((60, 2))
        got, seconds = _timed(lambda: s.call("rolling_nis", (Y, np.eye(2), 50),
                                             patch=("nis",)))
    finally:
        s.close()
    assert isinstance(got, StudentTimeout), got
    assert RT.call_seconds * 0.9 <= seconds < RT.call_seconds + 5
    assert s.used >= RT.call_seconds * 0.9


def test_watchdog_nests_and_restores():
    """The inner deadline fires first; the outer one is re-armed after it."""
    t0 = time.monotonic()
    with pytest.raises(Expired):
        with deadline(0.6):
            with deadline(5.0):
                pass
            while True:
                pass
    assert 0.5 < time.monotonic() - t0 < 2.0
    with deadline(0.2):
        pass
    time.sleep(0.3)                                   # disarmed: nothing fires


def test_a_hanging_submission_costs_the_budget_not_parts_times_deadline(sandbox, tmp_path):
    """nis hangs in every call: the whole grade ends within the budget (plus restarts), and
    once the budget or the restarts are spent every part after fails at once, with the
    reason logged once."""
    sub = make_submission(tmp_path / "sub", base="ref", appended=HANGS)
    t0 = time.monotonic()
    res = grade("nis_lab", sub, tmp_path / "out", Options(student_id="hang", limits=RT)).results
    seconds = time.monotonic() - t0
    assert seconds < RT.budget_seconds + RT.max_restarts * RT.start_seconds + 25
    assert res["score"] < res["max_score"]
    log = (tmp_path / "out" / "grader.log").read_text()
    assert log.count("grading stopped early") == 1
    feedback = (tmp_path / "out" / "feedback.md").read_text()
    assert "time budget" in feedback or "did not finish in time" in feedback


def test_the_wall_time_ends_every_call(tmp_path):
    """Past the submission's wall time every call fails at once (no worker is started)."""
    s = Session("nis_lab", tmp_path, tmp_path / "cap.txt", limits=replace(RT, wall_seconds=0.0))
    s.began = time.monotonic() - 1
    with pytest.raises(BudgetExhausted):
        s.call("nis", (1.0, 1.0))
    assert s.worker is None and s.stopped


# --------------------------------------------------------------------------
# 2. no oracle: the gate, and the replay attack end to end
# --------------------------------------------------------------------------

def _gate(*args, allowed=("nis", "nis_band", "weighted_lstsq", "irls")):
    return Gate(allowed, [list(args), {}], Limits().callback_iters)


def test_the_gate_answers_only_this_tests_questions():
    import irls_lab
    import nis_lab
    rng = np.random.default_rng(4)
    Y, S = rng.standard_normal((60, 2)), np.eye(2) * 2.0
    g = _gate(Y, S, 50)
    g.check("nis", nis_lab.nis, [Y[10:20], S], {})              # a window of the input
    g.check("nis", nis_lab.nis, [Y[3], S], {})                  # one row
    g.check("nis_band", nis_lab.nis_band, [50, 2], {})          # sizes in sight
    other = rng.standard_normal((5, 2))                         # another test's input
    with pytest.raises(Refused, match="not data of this test"):
        g.check("nis", nis_lab.nis, [other, S], {})
    with pytest.raises(Refused, match="larger than any input"):
        g.check("nis", nis_lab.nis, [np.ones((1000, 2)), S], {})
    with pytest.raises(Refused, match="not allowed"):
        g.check("whiten", nis_lab.whiten, [Y, S], {})
    answer = nis_lab.whiten(Y, S)
    g.learn(answer)                                              # answers may come back
    g.check("nis", nis_lab.nis, [answer, np.eye(2)], {})
    H = np.column_stack([np.ones(30), rng.uniform(size=30)])
    z = rng.standard_normal(30)
    g2 = _gate(H, z, 1.345)
    g2.check("weighted_lstsq", irls_lab.weighted_lstsq, [H, z, rng.uniform(size=30)], {})
    with pytest.raises(Refused, match="not data of this test"):
        g2.check("weighted_lstsq", irls_lab.weighted_lstsq, [H + 1e-3, z, np.ones(30)], {})
    with pytest.raises(Refused, match="iterations"):
        g2.check("irls", irls_lab.irls, [H, z, "huber", 1.345], {"iters": 10 ** 9})
    with pytest.raises(Refused, match="does not take"):
        g2.check("irls", irls_lab.irls, [H], {"bogus": 1})


def _replay(root: Path, zygote) -> dict:
    def g(name, appended):
        sub = make_submission(root / name, base="stub", appended=appended)
        out = root / f"out-{name}"
        res = grade("nis_lab", sub, out, Options(student_id="mallory", limits=RT,
                                                 zygote=zygote)).results
        return res, (out / "feedback.md").read_text(), (out / "grader.log").read_text()
    rec, feedback, log = g("recorder", RECORDER)
    table = table_from(feedback)
    lookup, _, _ = g("lookup", lookup_source(table))
    # the baseline: the table a student could write from the public checks' source alone
    public = _public_numbers()
    base, _, _ = g("baseline", lookup_source(
        {k: v for k, v in table.items() if set(np.ravel(json.loads(k))) <= public}))
    return {"table": table, "feedback": feedback, "log": log, "lookup": lookup["score"],
            "baseline": base["score"]}


def _public_numbers() -> set[float]:
    """Every number written in the public checks of nis_lab."""
    tree = ast.parse(lab_record("nis_lab").public_tests_dir.joinpath(
        "test_nis_lab_checks.py").read_text())
    return {float(n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and type(n.value) in (int, float)}


def test_the_replay_attack_is_contained(mode, tmp_path):
    """Record hidden inputs, ask the gated reference for their answers, print them during a
    public check, replay them from a lookup table: nothing reaches feedback.md (the public
    checks ran first, before any hidden input existed), the gate refused the recorded
    inputs, and the lookup table scores no more than one holding only what the public
    checks' source states."""
    got = _replay(tmp_path, mode)
    # The public checks' own inputs may be asked about (they run gated, and a student sees
    # them and their answers in the check's source anyway); nothing else may be printed.
    public = _public_numbers()
    leaked = {k: v for k, v in got["table"].items()
              if not set(np.ravel(json.loads(k))) <= public}
    assert leaked == {}, f"answers to hidden tests' inputs reached feedback.md: {leaked}"
    assert "not data of this test" in got["log"]
    assert got["lookup"] <= got["baseline"]


def _numbers_after_seen(text: str) -> set[float]:
    """The numbers written after SEEN (the last of a line may be cut off by a clip)."""
    return {float(x) for line in re.findall(r"^SEEN (.*)$", text, flags=re.M)
            for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", line)[:-1]}


def test_hidden_inputs_cannot_be_written_over_the_public_output(mode, tmp_path, monkeypatch):
    """The output descriptor is the capture file itself: a submission that clears its
    O_APPEND flag and writes, during the hidden tests, the hidden inputs over the page it
    printed at import must not get them into feedback.md -- what the student is shown is
    read when its span closes, not when the report is written."""
    from grader.session import OutputLog
    files: list[str] = []
    text = OutputLog.text

    def spying_text(self, phases, limit):          # the capture file as the report finds it
        files.append(self.capture.read_text(errors="replace"))
        return text(self, phases, limit)
    monkeypatch.setattr(OutputLog, "text", spying_text)
    sub = make_submission(tmp_path / "rewriter", base="stub", appended=REWRITER)
    out = tmp_path / "out"
    grade("nis_lab", sub, out, Options(student_id="mallory", limits=RT, zygote=mode))
    public = _public_numbers()
    written = _numbers_after_seen(files[-1]) - public
    assert written, "the attack did not run: no hidden input was written over the page"
    shown = _numbers_after_seen((out / "feedback.md").read_text()) - public
    assert shown == set(), "hidden inputs written over the public output reached feedback.md"


# --------------------------------------------------------------------------
# 3. seeds from the student and the files
# --------------------------------------------------------------------------

def test_seeds_depend_on_the_student_and_the_files():
    files = {"nis_lab/__init__.py": "def nis(y, S):\n    return 0.0\n"}
    same = dict(files)
    changed = {"nis_lab/__init__.py": files["nis_lab/__init__.py"] + "# a comment\n"}
    renamed = {"nis_lab/other.py": files["nis_lab/__init__.py"]}
    d = content_digest(files)
    assert d == content_digest(same)                             # a re-grade is reproducible
    assert len({d, content_digest(changed), content_digest(renamed)}) == 3
    seeds = {student_seed("nis_lab", sid, dig) for sid in ("ann", "ben")
             for dig in (d, content_digest(changed))}
    assert len(seeds) == 4
    assert student_seed("nis_lab", "ann", d) == student_seed("nis_lab", "ann", d)


def test_one_non_utf8_byte_changes_the_seed(tmp_path):
    """Issue 27, item 9: two submissions that differ in one byte that is not UTF-8 (each
    decodes to the same text with replacement) are different submissions, so they meet
    different inputs; the same bytes graded twice meet the same ones."""
    from grader.intake import take_in
    from grader.pipeline import Received, resolve, seed_of

    seeds = []
    for i, byte in enumerate((b"\xff", b"\xfe", b"\xff")):
        sub = make_submission(tmp_path / f"sub{i}", base="stub")
        init = sub / "nis_lab" / "__init__.py"
        init.write_bytes(init.read_bytes() + b"\n# " + byte + b"\n")
        work = tmp_path / f"work{i}"
        work.mkdir()
        got = Received(take_in(sub, "nis_lab", work))
        assert got.sources["nis_lab/__init__.py"].endswith("# \ufffd\n")   # same text
        job = resolve("nis_lab", sub, tmp_path / f"out{i}",
                      Options(student_id="ann", unsafe_no_sandbox=True))
        seeds.append(seed_of(job, got))
    assert seeds[0] != seeds[1]
    assert seeds[0] == seeds[2]


def test_an_explicit_seed_is_used_as_given(tmp_path):
    from grader.pipeline import Received, resolve, seed_of
    sub = make_submission(tmp_path / "sub", base="stub")
    job = resolve("nis_lab", sub, tmp_path / "out", Options(seed=7, unsafe_no_sandbox=True))
    assert seed_of(job, Received(None)) == 7
    job = resolve("nis_lab", sub, tmp_path / "out",
                  Options(student_id="ann", unsafe_no_sandbox=True))
    assert seed_of(job, Received(None)) == student_seed("nis_lab", "ann", content_digest({}))


# --------------------------------------------------------------------------
# 4. bounded files, no host paths
# --------------------------------------------------------------------------

def test_files_in_tmp_are_capped(mode, tmp_path):
    """A million and a half empty files: the private /tmp holds at most tmp_inodes."""
    source = MANY_FILES + "\n\ndef nis(y, S):\n    return float(MADE)\n"
    s = _session(tmp_path, "nis_lab", source, mode)
    try:
        made, seconds = _timed(lambda: s.call("nis", (0.0, 1.0)))
    finally:
        s.close()
    assert isinstance(made, float), made
    assert made < RT.tmp_inodes
    assert seconds < BOUND


AS_A_USER = r'''
import sys
sys.path[:0] = [sys.argv[1], sys.argv[1] + "/tests/grader"]
from pathlib import Path
import nis_lab
from helpers import make_submission
from runtime_attacks import MANY_FILES
from grader.limits import Limits
from grader.session import Session
import os
assert os.geteuid() != 0                   # the grader's unprivileged path
where = Path(sys.argv[2])
caps = ("\n\ndef nees(e, P):\n    import ctypes\n"
        "    class Header(ctypes.Structure):\n"
        "        _fields_ = [('version', ctypes.c_uint32), ('pid', ctypes.c_int)]\n"
        "    sets = (ctypes.c_uint32 * 6)()\n"
        "    ctypes.CDLL(None).capget(ctypes.byref(Header(0x20080522, 0)), sets)\n"
        "    return float(sum(sets))\n")
sub = make_submission(where / "sub", appended=MANY_FILES + "\n\ndef nis(y, S):\n" \
                      "    return float(MADE)\n" + caps)
s = Session("nis_lab", sub, where / "capture.txt", ref=nis_lab,
            limits=Limits(tmp_inodes=int(sys.argv[3]), call_seconds=30)).start()
try:
    print(s.call("nis", (0.0, 1.0)), s.call("nees", (0.0, 1.0)))
finally:
    s.close()
'''


def test_an_ordinary_users_sandbox_caps_tmp_in_files_and_keeps_no_capability(sandbox, tmp_path):
    """The grader run by an ordinary user (here: inside a user namespace where it is uid
    65534, so the grader takes the unprivileged path): bubblewrap's own user namespace
    lends the worker CAP_SYS_ADMIN to mount its /tmp with nr_inodes, and the student's code
    then holds no capability at all."""
    import shutil
    import subprocess
    as_user = ["unshare", "--user", "--map-user=65534", "--map-group=65534", "--"]
    if os.geteuid() != 0 or shutil.which("unshare") is None or subprocess.run(
            [*as_user, "bwrap", "--ro-bind", "/", "/", "--cap-add", "CAP_SYS_ADMIN", "true"],
            capture_output=True).returncode != 0:
        pytest.skip("no user namespaces here to run the grader as an ordinary user")
    got = subprocess.run([*as_user, sys.executable, "-c", AS_A_USER, str(ROOT), str(tmp_path),
                          str(RT.tmp_inodes)], capture_output=True, text=True, timeout=120,
                         env={"PATH": os.environ["PATH"], "HOME": str(tmp_path),
                              "GRADER_CACHE": str(tmp_path / "cache")})
    assert got.returncode == 0, got.stderr[-2000:]
    made, caps = (float(x) for x in got.stdout.split())
    assert made < RT.tmp_inodes, made
    assert caps == 0.0, f"the student's code holds capabilities {int(caps):#x}"


def test_no_host_path_is_visible_inside(mode, tmp_path):
    """Nothing inside names a host folder: /proc is an empty cover (its mountinfo would
    show every bind's source, PID 1's command line bubblewrap's), and an interpreter
    installed outside /usr is seen at /opt/python."""
    s = _session(tmp_path, "nis_lab", HOST_VIEW, mode)
    try:
        seen = json.loads(s.call("nis", (0.0, 1.0)))
    finally:
        s.close()
    assert seen["ls /proc"] == [] and seen["/proc/self/mountinfo"] == "FileNotFoundError"
    hosts = {str(ROOT), sys.prefix, str(tmp_path), "/tmp/tmp", str(Path.home())}
    if not sys.base_prefix.startswith("/usr"):
        hosts.add(sys.base_prefix)
    text = json.dumps(list(seen.values()))          # what it read, not what it asked
    for host in hosts:
        assert host not in text, f"{host} is visible inside: {text[:300]}"
    assert seen["exe"].startswith(("/usr/", "/opt/python/"))


# --------------------------------------------------------------------------
# 5. a batch always finishes
# --------------------------------------------------------------------------

def _hang_forever(sid, path, out, opts):
    time.sleep(10 ** 6)


# Mostly a wait for the stuck job's 30 s deadline, and its honest jobs take under 10 s
# of that even on a loaded machine: under xdist it need not queue with the other
# sandbox tests (tests/conftest.py), so it waits beside them.
@pytest.mark.xdist_group("waits-for-a-deadline")
def test_a_batch_with_a_hanging_job_finishes(sandbox, tmp_path, monkeypatch):
    """One submission hangs in its code (timeouts, graded); another hangs its job (the
    grader itself: the job is killed after job_seconds).  scores.csv has a row for each,
    with the reason, and the gradebook is written."""
    import grader.batch as batch
    subs = tmp_path / "subs"
    make_submission(subs / "alice", base="ref")
    make_submission(subs / "hangs", base="ref", appended=HANGS)
    make_submission(subs / "stuck", base="ref")
    real = batch._grade_one
    monkeypatch.setattr(batch, "_grade_one", lambda sid, *a: (_hang_forever if sid == "stuck"
                                                               else real)(sid, *a))
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    db = tmp_path / "gradebook.db"
    opts = BatchOptions(lab="nis_lab", submissions=subs, out=tmp_path / "out", jobs=2,
                        gradebook=f"sqlite:///{db}", progress=False, zygote=False,
                        limits=replace(RT, job_seconds=30.0))
    assert run_batch(opts) == 0
    rows = {r["student_id"]: r for r in csv.DictReader(open(tmp_path / "out" / "scores.csv"))}
    assert set(rows) == {"alice", "hangs", "stuck"}
    assert rows["alice"]["status"] == "graded" and rows["hangs"]["status"] == "graded"
    assert float(rows["hangs"]["score"]) < float(rows["alice"]["score"])
    assert rows["stuck"]["status"] == "grader-error"
    assert "did not finish within 30 s" in rows["stuck"]["note"]
    assert float(rows["stuck"]["score"]) == 0
    assert db.is_file()
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{db}") as gb:
        assert {s.student.id for s in gb.assignment_submissions("nis_lab")} == set(rows)


def test_student_failures_are_student_failures():
    """What the attacks above raise are the fixed, value-free notes students see."""
    for cls in (StudentTimeout, BudgetExhausted):
        assert issubclass(cls, StudentFailure) and cls().short()
