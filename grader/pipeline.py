"""Grade one submission: a short pipeline of named steps, one result record.

    intake -> start the worker -> load the reference -> static checks
           -> run the suites (failing closed) -> score -> write the reports

The order matters for speed: the worker (and with it the student's imports)
starts first, then this process loads the reference, pytest and the suites
while the worker warms up -- which is why the modules only the later steps
need (pytest, the plugin, the reports) are imported inside those steps.
Nothing is kept between runs except what pytest itself caches per process
(imported test modules, see :mod:`grader.labproxy`), and the environment is
left as it was.
"""

from __future__ import annotations

import importlib
import io
import os
import tempfile
import time
import tokenize
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

from course.labs import Lab
from course.labs import lab as lab_record

from . import cgroups
from .intake import Intake, SubmissionError, take_in
from .launch import mode_name, probe
from .limits import Limits
from .session import Session
from .workers import Zygote

if TYPE_CHECKING:
    from .noinv import NoInvReport
    from .plugin import Outcome

__all__ = ["GraderError", "SandboxRefused", "Options", "GradeResult", "grade", "suite_dir"]

HERE = Path(__file__).resolve().parent
TRUSTED_INI = HERE / "trusted.ini"
#: pytest's built-in plugins a grading run has no use for (each one costs every test a
#: round of hook calls): reporting, caching, doctests, log and warning capture, the
#: step-by-step modes.  The fixtures a check may use (tmp_path, monkeypatch) stay.
UNUSED_PLUGINS = ("terminal", "pastebin", "junitxml", "doctest", "cacheprovider", "legacypath",
                  "unraisableexception", "threadexception", "logging", "warnings",
                  "faulthandler", "stepwise", "setuponly", "setupplan", "unittest", "subtests")
#: pytest's command line for a grading run, after ``-c trusted.ini``: no conftest, no
#: plugin the environment names, none of the unused ones.
PYTEST_ARGS = ("--noconftest", "--disable-plugin-autoload",
               *(arg for name in UNUSED_PLUGINS for arg in ("-p", f"no:{name}")),
               "--import-mode=importlib", "-s")
#: environment variables through which pytest would take options or plugins from outside
PYTEST_ENV = ("PYTEST_ADDOPTS", "PYTEST_PLUGINS")


class GraderError(RuntimeError):
    """The grader itself could not run (exit status non-zero)."""


class SandboxRefused(GraderError):
    """No sandbox here, and --unsafe-no-sandbox was not given."""


@dataclass(frozen=True)
class Options:
    """How to grade: who the student is, the sandbox, the limits, where the public checks are."""

    student_id: str | None = None          # default: the submission's name
    unsafe_no_sandbox: bool = False
    hidden_visibility: str | None = None   # default: the lab's
    limits: Limits = field(default_factory=Limits)
    public_tests: Path | None = None       # default: labs/<lab>/tests of this checkout
    zygote: Zygote | None = None           # a batch job's warm sandbox, or None
    seed: int | None = None                # default: from the student id and the files


@dataclass(frozen=True)
class GradeResult:
    """What one grading run produced; ``results`` is exactly what results.json holds."""

    lab: str
    student_id: str
    score: float
    max_score: float
    sandboxed: bool
    out_dir: Path
    results: dict[str, Any]
    grader_errors: tuple[str, ...]
    seconds: float

    @property
    def tests(self) -> list[dict[str, Any]]:
        return self.results["tests"]


@dataclass(frozen=True)
class Job:
    """One grading run's settings, resolved."""

    lab: Lab
    submission: Path
    out_dir: Path
    suite_dir: Path                        # the hidden suite (the lab's, see suite_dir())
    student_id: str
    sandboxed: bool
    visibility: str
    limits: Limits
    public_tests: Path | None
    zygote: Zygote | None
    seed: int | None = None                # an explicit seed (else student_seed of id + files)


@dataclass(frozen=True)
class Received:
    """The intake step's result: the clean copy, or why there is none."""

    intake: Intake | None
    error: str | None = None

    @property
    def sources(self) -> dict[str, str]:
        return self.intake.sources if self.intake else {}


@dataclass(frozen=True)
class SuiteRun:
    """The run-the-suites step's result."""

    outcomes: tuple[Outcome, ...]
    errors: tuple[str, ...]


def suite_dir(lab: Lab) -> Path:
    """Where the lab's hidden suite is (the installed ``grader.suites.<lab>``)."""
    return HERE / "suites" / lab.name


# --------------------------------------------------------------------------
# the steps
# --------------------------------------------------------------------------

def resolve(lab: str, submission: Path, out_dir: Path, opts: Options) -> Job:
    """Check the lab and the sandbox; fill in the defaults."""
    try:
        record = lab_record(lab)
    except ValueError as exc:
        raise GraderError(str(exc)) from None
    sandboxed = not opts.unsafe_no_sandbox
    if sandboxed:
        require_sandbox(answer=False)        # the probe runs while the worker starts
    submission = Path(submission)
    public = opts.public_tests if opts.public_tests is not None else record.public_tests_dir
    return Job(record, submission, Path(out_dir), suite_dir(record),
               opts.student_id or submission.name.removesuffix(".zip"), sandboxed,
               opts.hidden_visibility or record.hidden_visibility, opts.limits,
               Path(public) if Path(public).is_dir() else None,
               opts.zygote if sandboxed else None, opts.seed)


def require_sandbox(answer: bool = True) -> None:
    """Refuse to grade without a sandbox; ``answer=False`` only starts the probe (or refuses
    at once when there is no bubblewrap at all)."""
    check = probe()
    if answer or check.done:
        if (why := check.reason()) is not None:
            raise SandboxRefused(
                f"no sandbox can be made here ({why}); refusing to run student code. "
                "See 'What the sandbox needs' in the instructor guide (bubblewrap, or "
                "container mode), or pass --unsafe-no-sandbox on a machine you can lose.")


def receive(job: Job, work: Path) -> Received:
    """Intake: a clean copy of the student's package in ``work``, never imported here."""
    try:
        return Received(take_in(job.submission, job.lab.name, work))
    except SubmissionError as exc:
        return Received(None, str(exc))


def start_worker(job: Job, got: Received, work: Path) -> Session:
    """The submission's session, its worker already starting (or refused: nothing to run)."""
    if got.intake is None:
        return Session(job.lab.name, work, work / "output.txt", limits=job.limits,
                       sandboxed=job.sandboxed).refuse(
                           f"the submission could not be read: {got.error}")
    return Session(job.lab.name, got.intake.root, work / "output.txt", limits=job.limits,
                   sandboxed=job.sandboxed,
                   preimport=named_preimports(job.lab.preimport, got.intake.sources),
                   zygote=job.zygote).start()


def named_preimports(candidates: tuple[str, ...], sources: Mapping[str, str]
                     ) -> tuple[str, ...]:
    """The lab's pre-imports that the submission's code names, in their order.

    A pre-import is a courtesy to code that imports a module inside a call (which
    would cost the call its deadline), and the dearest are dear: ``scipy.stats``
    takes 0.8 s of a fresh worker's start, twice NumPy and ``scipy.special``
    together.  So a module is imported for a submission only if the code, read as
    tokens and never run, uses its last name (``stats`` for ``scipy.stats``: in
    ``import scipy.stats``, ``from scipy import stats``, ``scipy.stats.chi2``).
    Names in strings, docstrings and comments do not count.  Code that cannot be
    tokenised gets every candidate.
    """
    if not candidates:
        return ()
    names: set[str] = set()
    for text in sources.values():
        try:
            names.update(tok.string for tok in tokenize.generate_tokens(
                io.StringIO(text).readline) if tok.type == tokenize.NAME)
        except (tokenize.TokenError, SyntaxError):
            return tuple(candidates)
    return tuple(m for m in candidates if m.rpartition(".")[2] in names)


def load_reference(job: Job) -> ModuleType:
    """The reference package, in this trusted process (it imports what it needs)."""
    return importlib.import_module(job.lab.name)


@contextmanager
def _pytest_environment() -> Iterator[None]:
    """No option or plugin reaches pytest from the environment, and whatever pytest sets
    (PYTEST_CURRENT_TEST) is undone: the environment afterwards is the one before."""
    saved = dict(os.environ)
    for k in PYTEST_ENV:
        os.environ.pop(k, None)
    try:
        yield
    finally:
        if dict(os.environ) != saved:
            os.environ.clear()
            os.environ.update(saved)


def run_suites(job: Job, session: Session, ref: ModuleType, got: Received) -> SuiteRun:
    """The hidden suite and the public checks, in this process, calling the worker."""
    import pytest

    from .labproxy import proxy_for, serving
    from .plugin import GraderPlugin
    from .reference import memoized

    hidden = job.suite_dir
    plugin = GraderPlugin(session=session, reference=ref,
                          seed_value=seed_of(job, got),
                          suite_dir=hidden, public_points=job.lab.public_points,
                          hidden_visibility=job.visibility, test_seconds=job.limits.test_seconds)
    args = ["-c", str(TRUSTED_INI), "--rootdir", str(HERE), *PYTEST_ARGS]
    if job.public_tests is not None:
        # The public checks first, in a worker no hidden test has met (Session.begin_hidden):
        # what their output shows the student was printed, and read, before any hidden input
        # existed.
        # The public rules check is left out: the rules line charges the same finding once.
        args += [str(job.public_tests), "--ignore",
                 str(job.public_tests / job.lab.rules_check.name)]
    args.append(str(hidden))
    package_dir = got.intake.package_dir if got.intake else None
    with (_pytest_environment(), serving(proxy_for(job.lab.name, ref), session, package_dir),
          memoized(ref, job.lab.memoize)):
        code = int(pytest.main(args, plugins=[plugin]))
    errors = list(plugin.errors)
    if code not in (0, 1):          # 0 all passed, 1 some failed; anything else is ours
        errors.append(f"pytest exited with status {code}")
    lost = plugin.lost()
    if lost or plugin.collected != len(plugin.outcomes):
        errors.append(f"{plugin.collected} tests collected but "
                      f"{plugin.collected - len(lost)} reported")
    return SuiteRun(tuple(plugin.outcomes.values()), tuple(errors))


def seed_of(job: Job, got: Received) -> int:
    """The randomised tests' seed: ``job.seed`` if given, else from the student and the files."""
    from .harness import content_digest, student_seed

    if job.seed is not None:
        return int(job.seed)
    return student_seed(job.lab.name, job.student_id, content_digest(got.sources))


def fail_closed(run: SuiteRun) -> SuiteRun:
    """A run that did not complete counts nothing: every test failed, at 0."""
    if not run.errors:
        return run
    return SuiteRun(tuple(replace(o, score=0.0, status="failed",
                                  output=o.output or "not graded: the grading run did not "
                                  "complete") for o in run.outcomes), run.errors)


def static_checks(got: Received) -> NoInvReport:
    """The no-inverse rule, read from the sources (nothing of them runs here)."""
    from .noinv import check_sources

    return check_sources(got.sources)


def score(job: Job, run: SuiteRun, rules: NoInvReport, session: Session,
          got: Received, seconds: float) -> GradeResult:
    """Charge the inverse penalty once, build results.json."""
    from . import report
    max_points = sum(o.points for o in run.outcomes)
    earned = sum(o.score for o in run.outcomes)
    penalty = round(job.lab.inverse_penalty * max_points, 6)
    line = report.rules_line(rules, session.inv_calls, penalty, charge=earned > 0)
    results = report.build_results(job.lab.name, run.outcomes, line,
                                   _summary(job, session, got, run.errors), seconds)
    results["extra_data"].update({"student_id": job.student_id, "sandboxed": job.sandboxed,
                                  "sandbox": _mode(job), "grader_errors": list(run.errors)})
    return GradeResult(job.lab.name, job.student_id, results["score"], results["max_score"],
                       job.sandboxed, job.out_dir, results, run.errors, seconds)


def write_reports(job: Job, result: GradeResult, session: Session, run: SuiteRun,
                  rules: NoInvReport) -> None:
    """results.json and feedback.md (the student's), grader.log (the instructor's)."""
    from . import report
    report.write_results(job.out_dir, result.results)
    (job.out_dir / "feedback.md").write_text(report.feedback_markdown(job.lab.name,
                                                                      result.results))
    tally = (f"calls: {session.calls}, restarts: {session.restarts}, budget used: "
             f"{session.used:.2f} s, inverse-spy count: {session.inv_calls}")
    line = next((t for t in result.tests if report.line_id(t) == report.RULES_ID), None)
    (job.out_dir / "grader.log").write_text(report.grader_log(
        session.events, run.outcomes, rules.review, run.errors, tally,
        session.output.text(("hidden",), job.limits.log_output_bytes), rules=line))


def _mode(job: Job) -> str:
    """How the submission was isolated: fresh, zygote, container, or none (unsafe)."""
    return mode_name(zygote=job.zygote is not None) if job.sandboxed else "none"


def _summary(job: Job, session: Session, got: Received, errors: tuple[str, ...]) -> str:
    """The results' overall output: how the submission was graded, and its own output."""
    lines = [f"{job.lab.name}, submission {job.student_id}."]
    if not job.sandboxed:
        lines.append("WARNING: graded WITHOUT a sandbox (--unsafe-no-sandbox): the submission "
                     "ran with the grader's own file and network access.")
    if got.error:
        lines.append(f"The submission could not be graded: {got.error}. Every test scores 0.")
    elif session.import_error:
        lines.append(f"Your package could not be used: {session.import_error}. "
                     "Every test scores 0.")
    if got.intake is not None:
        if got.intake.refused:
            lines.append("Refused (not copied into the grader): " + ", ".join(got.intake.refused))
        if got.intake.ignored:
            lines.append("Ignored: " + ", ".join(got.intake.ignored[:30]))
    if errors:
        lines.append("The grading run did not complete; no test counts. An instructor has "
                     "been told.")
    out = session.output.text(("import", "public"), job.limits.output_bytes)
    if out.strip():
        lines += ["", "Output of your code (import and public checks; truncated):", out.rstrip()]
    if "hidden" in session.output.phases():
        lines.append("(Output printed during hidden tests is not shown.)")
    return "\n".join(lines)


# --------------------------------------------------------------------------
# the pipeline
# --------------------------------------------------------------------------

def grade(lab: str, submission: Path | str, out_dir: Path | str,
          opts: Options | None = None) -> GradeResult:
    """Grade one submission; the reports are written to ``out_dir``.

    Raises :class:`GraderError` (after writing the reports, every test at 0)
    when the grading run itself did not complete, and :class:`SandboxRefused`
    when no sandbox can be made and ``opts.unsafe_no_sandbox`` is not set.
    """
    t0 = time.monotonic()
    job = resolve(lab, Path(submission), Path(out_dir), opts or Options())
    with tempfile.TemporaryDirectory(prefix="grader-") as tmp:
        work = Path(tmp)
        got = receive(job, work)
        session = start_worker(job, got, work)
        session.events.append(f"sandbox: {_mode(job)}; {cgroups.status(job.limits)}")
        try:
            if job.sandboxed:
                require_sandbox()            # the probe's verdict, before anything counts
            session.ref = load_reference(job)
            rules = static_checks(got)
            run = fail_closed(run_suites(job, session, session.ref, got))
            result = score(job, run, rules, session, got, time.monotonic() - t0)
            write_reports(job, result, session, run, rules)
        finally:
            session.close()
    if result.grader_errors:
        raise GraderError("; ".join(result.grader_errors))
    return result
