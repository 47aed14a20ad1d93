"""The pytest plugin the trusted grading process runs with.

It provides the fixtures hidden tests use (``student``, ``ref``, ``credit``,
``rng``, ``seed``), gives each test its deadline, and turns pytest's reports
into per-test outcomes *without* ever keeping pytest's own text for a hidden
test: what a student sees of a hidden failure is the test's fixed ``fail``
message plus a harness-made note.  It also counts what was collected against
what reported, so a run that lost tests fails closed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from .harness import Credit, Mismatch, rng_for
from .proxy import Student, StudentFailure


@dataclass
class Outcome:
    nodeid: str
    name: str
    hidden: bool
    points: float
    score: float = 0.0
    status: str = "failed"
    output: str = ""
    visibility: str = "visible"
    instructor: str = ""          # never shown to the student
    reported: bool = False
    seconds: float = 0.0
    order: int = 0


@dataclass
class GraderPlugin:
    lab: str
    session: object                  # proxy.Session
    reference: object                # the reference module
    seed_value: int
    suite_dir: Path
    public_points: float = 1.0
    hidden_visibility: str = "after_due_date"
    outcomes: dict = field(default_factory=dict)
    collected: int = 0
    errors: list = field(default_factory=list)

    # -- fixtures ----------------------------------------------------------
    @pytest.fixture(scope="session")
    def student(self):
        return Student(lambda: self.session)

    @pytest.fixture(scope="session")
    def ref(self):
        return self.reference

    @pytest.fixture
    def credit(self):
        return Credit()

    @pytest.fixture
    def seed(self):
        return self.seed_value

    @pytest.fixture
    def rng(self, request):
        return rng_for(self.seed_value, request.node.name)

    # -- collection ----------------------------------------------------------
    def _is_hidden(self, item):
        try:
            return Path(str(item.path)).resolve().is_relative_to(self.suite_dir.resolve())
        except (OSError, ValueError):
            return False

    def pytest_collection_modifyitems(self, session, config, items):
        for i, item in enumerate(items):
            hidden = self._is_hidden(item)
            fn = getattr(item, "function", None)
            meta = getattr(fn, "_grader_spec", None)
            doc = (getattr(fn, "__doc__", None) or "").strip().splitlines()
            name = doc[0].strip() if doc else item.name
            if hidden and meta is None:
                self.errors.append(f"hidden test without @spec: {item.nodeid}")
                meta = {"points": 0.0, "fail": "", "timeout": 10.0, "visibility": None}
            if hidden:
                vis = meta["visibility"] or self.hidden_visibility
                points = meta["points"]
            else:
                vis, points = "visible", self.public_points
            self.outcomes[item.nodeid] = Outcome(item.nodeid, name, hidden, points,
                                                 visibility=vis, order=i)

    def pytest_collection_finish(self, session):
        self.collected = len(session.items)

    def pytest_collectreport(self, report):
        if report.failed:
            self.errors.append(f"collection failed: {report.nodeid}")

    # -- running -------------------------------------------------------------
    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_call(self, item):
        out = self.outcomes.get(item.nodeid)
        meta = getattr(getattr(item, "function", None), "_grader_spec", None) or {}
        self.session.phase = "hidden" if (out and out.hidden) else "public"
        self.session.deadline = time.monotonic() + float(meta.get("timeout", 30.0))
        try:
            yield
        finally:
            self.session.deadline = None
            self.session.phase = "between"

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_makereport(self, item, call):
        result = yield
        rep = result.get_result()
        out = self.outcomes.get(item.nodeid)
        if out is None:
            return
        if rep.when == "setup" and not rep.failed:
            return
        if rep.when == "teardown" and not rep.failed:
            return
        if rep.when == "teardown" and out.reported:
            if rep.failed and out.status == "passed":       # fail closed
                out.status, out.score = "failed", 0.0
                out.output = "the test did not finish cleanly"
            return
        out.reported = True
        out.seconds = float(getattr(rep, "duration", 0.0) or 0.0)
        meta = getattr(getattr(item, "function", None), "_grader_spec", None) or {}
        credit = item.funcargs.get("credit") if hasattr(item, "funcargs") else None
        exc = call.excinfo.value if call.excinfo is not None else None
        frac = credit.fraction() if isinstance(credit, Credit) else None
        if rep.passed:
            fraction = 1.0 if frac is None else frac
        else:
            fraction = 0.0 if frac is None else frac
        if rep.skipped:
            fraction = 0.0                       # nothing ever defaults to a pass
        out.score = round(out.points * fraction, 6)
        out.status = "passed" if fraction == 1.0 and rep.passed else "failed"
        out.output, out.instructor = self._message(out, meta, exc, credit, rep)

    def _message(self, out, meta, exc, credit, rep):
        notes = []
        instructor = ""
        if isinstance(credit, Credit):
            notes += credit.failed_messages()
        if exc is not None:
            if isinstance(exc, StudentFailure):
                notes.append(exc.short())
                instructor = f"{type(exc).__name__}: {exc}"[:500]
            elif isinstance(exc, Mismatch):
                notes.append(exc.note)
            elif isinstance(exc, AssertionError):
                instructor = "assertion failed"
            elif isinstance(exc, pytest.skip.Exception):
                notes.append("not run")
            else:
                notes.append("the grader could not complete this check")
                instructor = f"grader error {type(exc).__name__}: {exc}"[:500]
        if out.status == "passed":
            return "", instructor
        if out.hidden:
            head = meta.get("fail") or "check failed"
            text = head + ("" if not notes else "\n- " + "\n- ".join(dict.fromkeys(notes)))
            return text, instructor
        # public checks: the student has the test's source, so its own text is fair
        text = "; ".join(dict.fromkeys(notes)) if notes else ""
        if not text and rep.longrepr is not None:
            text = str(getattr(rep, "longreprtext", ""))[-1500:]
        return text or "check failed", instructor

    def lost(self):
        """Collected tests that never reported (a crash of the run itself)."""
        return [o for o in self.outcomes.values() if not o.reported]
