"""The runtime side doors of issue 27 (items 17, 11, 4, 5): what a submission can make
the grader write, and what of it reaches the student or the instructor's log.

Each attack is graded end to end in both sandbox modes (a fresh sandbox, and a worker
forked from a warm zygote as root) with the short limits of the runtime red team.
"""

from __future__ import annotations

import re
from dataclasses import replace

import pytest
from helpers import make_submission
from runtime_attacks import (
    CAPTURE_CROSSER,
    CAPTURE_MARK,
    COUNT_FORGER,
    FORGED,
    IMPORT_FORGER,
    LOG_FLOODER,
    LOG_FORGER,
    RAW_IMPORT_FAILED,
    SPY_COUNT_MARK,
)
from test_redteam_runtime import RT

from grader.pipeline import Options, grade


def _graded(tmp_path, name, appended, mode, base="ref", limits=RT):
    sub = make_submission(tmp_path / name, base=base, appended=appended)
    out = tmp_path / f"out-{name}"
    res = grade("nis_lab", sub, out, Options(student_id=name, limits=limits,
                                             zygote=mode)).results
    return res, (out / "feedback.md").read_text(), (out / "grader.log").read_text()


def _forged_lines(log: str) -> list[str]:
    """grader.log's lines on which the marker stands as if the log had written it: not
    quoted student output (``| ``) and not after an escaped newline of a message."""
    return [ln for ln in log.splitlines() if FORGED in ln and not ln.startswith("| ")
            and "\\n" not in ln.split(FORGED)[0]]


@pytest.mark.parametrize("source", [LOG_FORGER, IMPORT_FORGER], ids=["call", "import"])
def test_newlines_in_student_text_forge_no_log_line(mode, tmp_path, source):
    """Issue 27, item 17: a message or printout with newlines in it stays on its own
    line of grader.log, escaped; the forged "passed", "review:" and "grader error:"
    lines appear nowhere as lines."""
    _, _, log = _graded(tmp_path, "forger", source, mode)
    assert FORGED in log                                   # the attack reached the log
    assert _forged_lines(log) == []
    assert not re.search(rf"^(review|grader error): {FORGED}", log, re.M)
    assert "\r" not in log and "\u2028" not in log


def test_a_flood_of_refused_callbacks_leaves_a_bounded_log(mode, tmp_path):
    """Issue 27, item 11: thousands of refused callbacks a second, each named with 3,990
    characters, were 8 kB of grader.log apiece with no cap; now the log keeps at most
    MAX_EVENTS events of at most EVENT_CHARS characters and one summary line."""
    from grader.session import EVENT_CHARS, MAX_EVENTS
    # a budget long enough for well over MAX_EVENTS refusals on a loaded machine (measured
    # under load: about 40 a second, each a round trip through the worker)
    _, _, log = _graded(tmp_path, "flooder", LOG_FLOODER, mode,
                        limits=replace(RT, budget_seconds=15.0))
    events = [ln for ln in log.splitlines() if ln.startswith("event: ")]
    summary = [ln for ln in events if "more events not logged" in ln]
    assert len(summary) == 1                                 # the flood happened, counted
    refused = int(re.search(r"\.\.\. (\d+) more events", summary[0])[1])
    assert refused > 100
    # besides: the kept events (each costs a restart, or stops grading: bounded)
    assert len(events) <= MAX_EVENTS + RT.max_restarts + 2
    assert any("grading stopped early" in ln for ln in events)     # kept, not summarised
    assert all(len(ln) <= len("event: ") + EVENT_CHARS + 3 for ln in events
               if ln not in summary)
    assert len(log) < MAX_EVENTS * (EVENT_CHARS + 10) + 100_000    # tests and output besides


def test_the_event_log_is_capped_and_summarised(tmp_path):
    """The cap itself, without a worker: 10,000 events of two kinds and 50 distinct ones
    leave MAX_EVENTS lines, the last a count of what was left out, by kind."""
    from grader.session import MAX_EVENT_KINDS, MAX_EVENTS, Session
    s = Session("nis_lab", tmp_path, tmp_path / "cap.txt", limits=RT)
    for i in range(10_000):
        s._event(("refused: " if i % 2 else "timed out: ") + "x" * 5000)
    for i in range(50):
        s._event(f"kind {i:02d} " + "y" * 100)
    s._event("grading stopped early: a kept event", keep=True)
    assert len(s.events) == MAX_EVENTS + 1
    assert s.events[-2] == "grading stopped early: a kept event"
    left_out = 10_000 + 50 - (MAX_EVENTS - 1)
    assert s.events[-1].startswith(f"... {left_out} more events not logged")
    assert s.events[-1].count(" x '") <= MAX_EVENT_KINDS + 1          # "other" besides
    assert sum(map(len, s.events)) < MAX_EVENTS * 600 + 2000


def test_a_forged_exception_name_reaches_no_one(mode, tmp_path):
    """Issue 27, item 4: a raw ImportFailed whose ``exc`` is not an exception name (here a
    marker standing for 96 bytes of a hidden input) is a broken worker: the student is
    told the package could not be used, never the name; the instructor's log says the
    message was invalid."""
    res, feedback, log = _graded(tmp_path, "rawimport", RAW_IMPORT_FAILED, mode)
    import json
    assert "RT3LEAK" not in feedback and "RT3LEAK" not in json.dumps(res)
    assert "RT3LEAK" not in log
    assert "invalid ImportFailed message (exc: not a known exception name)" in log
    assert res["score"] == 0


def test_every_worker_message_field_is_checked():
    """The value checks one by one (the protocol's decoder checks only the types)."""
    from grader.sandbox.protocol import (
        Callback,
        ErrorReply,
        Hello,
        ImportFailed,
        Reply,
        ReplyError,
    )
    from grader.session import InvalidMessage, validate
    good = [Hello(("nis",), {"N": 3}, 0, 0.5), ImportFailed("ValueError", "m"),
            ImportFailed("BaseException"), Reply(1.0, 2), Reply(1.0, 10 ** 8 + 3),
            ErrorReply(ReplyError.RAISED, "LinAlgError", "m", 0),
            ErrorReply(ReplyError.MISSING, "", "nis", 0), Callback("nis", [1.0], {"S": 1.0})]
    for msg in good:
        assert validate(msg) is msg
    bad = [Hello(("nis\nx",)), Hello((), {"not a name": 1}), Hello(import_seconds=float("nan")),
           Hello(import_seconds=-1.0), Hello(inv_calls=-1), ImportFailed("RT3LEAK 482ab538"),
           ImportFailed("valueerror"), Reply(1.0, 10 ** 9),
           Reply(1.0, 2 * 10 ** 8), Reply(1.0, 10 ** 6 + 1),       # not what a spy counts
           ErrorReply(ReplyError.RAISED, "SecretError"),
           ErrorReply(ReplyError.MISSING, "ValueError"),
           Callback("n" * 10 + " leak"), Callback("nis", [], {"a b": 1})]
    for msg in bad:
        with pytest.raises(InvalidMessage):
            validate(msg)


def test_nothing_crosses_a_restart_in_the_capture_file(mode, tmp_path):
    """Issue 27, item 4: each worker writes to a capture file of its own, so the size (or
    the blocks and holes) one worker leaves in it is not there for the next."""
    _, _, log = _graded(tmp_path, "crosser", CAPTURE_CROSSER, mode)
    assert f"SEEN {CAPTURE_MARK}" not in log
    assert "SEEN" not in log                                 # no later worker saw a mark
    assert int(re.search(r"restarts: (\d+)", log)[1]) >= 1    # a later worker there was


def test_no_number_the_worker_sets_reaches_the_student(mode, tmp_path):
    """Issue 27, item 5: every answer claims 967,727 inverses; the rules line charges the
    penalty (an inverse was reported) but shows no count ("at least one"), so the claim
    carries one bit, the one the penalty already tells."""
    import json
    res, feedback, _ = _graded(tmp_path, "counter", COUNT_FORGER, mode)
    line = next(t for t in res["tests"] if "no-inv" in t["tags"])
    assert line["extra_data"]["charged"]                     # the claim is believed: a penalty
    shown = json.dumps(res) + feedback
    assert str(SPY_COUNT_MARK) not in shown
    assert "saw at least one computation" in shown          # said, and no count given
    assert not re.findall(r"saw \d+ computation", shown)
