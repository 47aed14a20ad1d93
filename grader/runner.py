"""Grade one submission: intake, sandboxed worker, trusted pytest, reports.

The order matters for speed: the worker (and with it the student's imports)
starts first, then this process loads pytest, the reference and the suites
while the worker warms up.
"""

from __future__ import annotations

import importlib
import os
import shutil
import sys
import tempfile
import time
import types
from dataclasses import dataclass
from pathlib import Path

from . import intake as intake_mod
from . import noinv, report
from .harness import student_seed
from .sandbox import Limits, sandbox_available

HERE = Path(__file__).resolve().parent
SUITES = HERE / "suites"
LABS = ("nis_lab", "wls_lab", "irls_lab")
TRUSTED_INI = HERE / "trusted.ini"


class GraderError(RuntimeError):
    """The grader itself could not run (exit status non-zero)."""


class SandboxRefused(GraderError):
    """No sandbox here, and --unsafe-no-sandbox was not given."""


@dataclass
class Options:
    student_id: str | None = None
    unsafe_no_sandbox: bool = False
    hidden_visibility: str | None = None
    limits: Limits | None = None
    public_tests: Path | None = None      # default: labs/<lab>/tests of this checkout
    zygote: object | None = None          # sandbox.Zygote of a batch job, or None


def suite_config(lab):
    mod = importlib.import_module(f"grader.suites.{lab}")
    return {"no_inv_penalty": float(getattr(mod, "NO_INV_PENALTY", 10.0)),
            "public_points": float(getattr(mod, "PUBLIC_POINTS", 1.0)),
            "hidden_visibility": getattr(mod, "HIDDEN_VISIBILITY", "after_due_date"),
            "preimport": tuple(getattr(mod, "WORKER_PREIMPORT", ()))}


def public_tests_dir(lab, opts):
    if opts.public_tests is not None:
        return Path(opts.public_tests)
    d = HERE.parent / "labs" / lab / "tests"
    return d if d.is_dir() else None


class _Current:
    """The submission being graded in this process (a batch job grades many)."""
    session = None
    package_dir = None


_PROXIES: dict = {}


def _proxy_module(lab, ref):
    """What ``import <lab>`` gives the public tests: calls go to the worker.

    One module object per lab and process, dispatching to whichever
    submission is being graded now, so test modules imported once stay
    valid for the next student.  ``__file__`` points at the trusted copy of
    the current submission's sources, so a public rules check can *read*
    (never import) them.  Plain constants the lab hands out (an index, a
    factor) are the lab's own, taken from the reference: they are given data,
    not something the student writes.
    """
    from .proxy import Student

    if lab in _PROXIES:
        return _PROXIES[lab]
    mod = types.ModuleType(lab, f"grader proxy for the submitted {lab}")
    student = Student(lambda: _Current.session)
    for name in dir(ref):
        value = getattr(ref, name)
        if not name.startswith("_") and isinstance(value, (bool, int, float, str)):
            setattr(mod, name, value)

    def __getattr__(name):
        if name == "__file__":
            if _Current.package_dir is None:
                raise AttributeError(name)
            return str(Path(_Current.package_dir) / "__init__.py")
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(student, name)

    mod.__getattr__ = __getattr__
    mod.__path__ = []          # a package: `from lab import x` works, submodules do not
    _PROXIES[lab] = mod
    return mod


def _noinv_line(rep, spy_calls, penalty, ok_to_score):
    found = [str(f) for f in rep.violations]
    if spy_calls:
        found.append(f"the worker saw {spy_calls} call(s) to an inverse from your code")
    failed = bool(found) and ok_to_score
    lines = []
    if found:
        lines.append("Explicit inverses found (solve with a factorisation instead):")
        lines += [f"  {x}" for x in found[:20]]
    if rep.review:
        lines.append("Flagged for review by an instructor (no penalty by itself):")
        lines += [f"  {x}" for x in rep.review[:20]]
    if rep.unparsable:
        lines.append("Files that could not be parsed: " + ", ".join(rep.unparsable))
    if not lines:
        lines.append("No explicit inverse found.")
    return {
        "name": "No-inverse rule: no inv/pinv/pinvh, no np.matrix .I or ** -1",
        "score": -penalty if failed else 0.0,
        "max_score": 0.0,
        "status": "failed" if failed else "passed",
        "output": "\n".join(lines),
        "output_format": "text",
        "visibility": "visible",
        "tags": ["rule", "no-inv"] + (["review"] if rep.review else []),
    }


def grade(lab, submission, out_dir, opts: Options | None = None, runner=None):
    """Grade one submission; returns the results dict (also written to out_dir)."""
    t0 = time.monotonic()
    opts = opts or Options()
    if lab not in LABS:
        raise GraderError(f"unknown lab {lab!r}; choose one of {', '.join(LABS)}")
    submission = Path(submission)
    out_dir = Path(out_dir)
    sandboxed = not opts.unsafe_no_sandbox
    if sandboxed:
        why = sandbox_available()
        if why is not None:
            raise SandboxRefused(
                f"no sandbox can be made here ({why}); refusing to run student code. "
                "Install bubblewrap, or pass --unsafe-no-sandbox on a machine you can lose.")
    student_id = opts.student_id or submission.name.removesuffix(".zip")
    cfg = suite_config(lab)
    visibility = opts.hidden_visibility or cfg["hidden_visibility"]
    limits = opts.limits or Limits()
    work = Path(tempfile.mkdtemp(prefix="grader-"))
    notes = []
    session = None
    try:
        from .proxy import Session
        try:
            taken = intake_mod.take_in(submission, lab, work)
            intake_error = None
        except intake_mod.SubmissionError as exc:
            taken, intake_error = None, str(exc)
        capture = work / "output.txt"
        if taken is not None:
            session = Session(lab, taken.root, capture, limits=limits, sandboxed=sandboxed,
                              preimport=cfg["preimport"],
                              zygote=opts.zygote if sandboxed else None)
            session.start()                          # overlap the student's imports with ours
        else:
            session = Session(lab, work, capture, limits=limits, sandboxed=sandboxed)
            session.import_error = f"the submission could not be read: {intake_error}"
        ref = importlib.import_module(lab)           # the reference, in this trusted process
        for mod in cfg["preimport"]:                 # what the reference will need anyway,
            importlib.import_module(mod)             # loaded while the worker loads its own
        session.ref = ref
        rep = noinv.check_sources(taken.sources if taken else {})
        plugin = _run_pytest(lab, session, ref, student_id, visibility, cfg, opts,
                             taken.package_dir if taken else None)
        outcomes = list(plugin.outcomes.values())
        grader_errors = list(plugin.errors)
        lost = plugin.lost()
        if lost or plugin.collected != len(plugin.outcomes):
            grader_errors.append(
                f"{plugin.collected} tests collected but {plugin.collected - len(lost)} reported")
        if grader_errors:                             # fail closed: nothing counts
            for o in outcomes:
                o.score, o.status = 0.0, "failed"
                o.output = o.output or "not graded: the grading run did not complete"
        earned = sum(o.score for o in outcomes)
        line = _noinv_line(rep, session.inv_calls, cfg["no_inv_penalty"], earned > 0)
        if taken is not None:
            if taken.refused:
                notes.append("Refused (not copied into the grader): " + ", ".join(taken.refused))
            if taken.ignored:
                notes.append("Ignored: " + ", ".join(taken.ignored[:30]))
        summary = _summary(lab, student_id, sandboxed, session, intake_error, notes,
                           grader_errors, limits)
        results = report.build_results(lab, outcomes, line, summary, time.monotonic() - t0)
        results["extra_data"].update({"student_id": student_id, "sandboxed": sandboxed,
                                      "grader_errors": grader_errors})
        report.write_results(out_dir, results)
        (out_dir / "feedback.md").write_text(report.feedback_markdown(lab, results))
        _write_log(out_dir, session, plugin, rep, grader_errors)
        if grader_errors:
            raise GraderError("; ".join(grader_errors))
        return results
    finally:
        if session is not None:
            session.close()
        shutil.rmtree(work, ignore_errors=True)


def _summary(lab, student_id, sandboxed, session, intake_error, notes, grader_errors, limits):
    lines = [f"{lab}, submission {student_id}."]
    if not sandboxed:
        lines.append("WARNING: graded WITHOUT a sandbox (--unsafe-no-sandbox): the submission "
                     "ran with the grader's own file and network access.")
    if intake_error:
        lines.append(f"The submission could not be graded: {intake_error}. Every test scores 0.")
    elif session.import_error:
        lines.append(f"Your package could not be used: {session.import_error}. Every test scores 0.")
    lines += notes
    if grader_errors:
        lines.append("The grading run did not complete; no test counts. An instructor has "
                     "been told.")
    out = session.output(("import", "public"), limits.output_bytes) if session else ""
    if out.strip():
        lines += ["", "Output of your code (import and public checks; truncated):", out.rstrip()]
    if any(p == "hidden" for p, _, _ in getattr(session, "output_spans", [])):
        lines.append("(Output printed during hidden tests is not shown.)")
    return "\n".join(lines)


def _write_log(out_dir, session, plugin, rep, grader_errors):
    """Instructor-only detail: exceptions and events, never shown to a student."""
    lines = ["# grader log (instructor only)"]
    lines += [f"event: {e}" for e in session.events]
    for o in sorted(plugin.outcomes.values(), key=lambda o: o.order):
        lines.append(f"{o.seconds:6.3f} s  {o.status:6s} {o.score:g}/{o.points:g}  {o.nodeid}"
                     + (f"  [{o.instructor}]" if o.instructor else ""))
    lines += [f"review: {f}" for f in rep.review]
    lines += [f"grader error: {e}" for e in grader_errors]
    lines.append(f"calls: {session.calls}, restarts: {session.restarts}, "
                 f"budget used: {session.used:.2f} s, inverse-spy count: {session.inv_calls}")
    hidden_out = session.output(("hidden",), 4_000) if session.capture.exists() else ""
    if hidden_out.strip():              # withheld from the student, kept for the instructor
        lines += ["", "student output during hidden tests (truncated):", hidden_out.rstrip()]
    (out_dir / "grader.log").write_text("\n".join(lines) + "\n")


def _run_pytest(lab, session, ref, student_id, visibility, cfg, opts, package_dir):
    import pytest

    from .plugin import GraderPlugin

    suite_dir = SUITES / lab
    public = public_tests_dir(lab, opts)
    plugin = GraderPlugin(lab=lab, session=session, reference=ref,
                          seed_value=student_seed(lab, student_id), suite_dir=suite_dir,
                          public_points=cfg["public_points"], hidden_visibility=visibility)
    args = ["-c", str(TRUSTED_INI), "--rootdir", str(HERE), "--noconftest",
            "-p", "no:cacheprovider", "-p", "no:terminal", "-p", "no:pastebin",
            "-p", "no:junitxml", "-p", "no:doctest", "-p", "no:legacypath",
            "-p", "no:unraisableexception", "-p", "no:threadexception",
            "--import-mode=importlib", "-s",
            str(suite_dir)]
    if public is not None:
        args.append(str(public))
    os.environ["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"
    saved_env = {k: os.environ.pop(k) for k in ("PYTEST_ADDOPTS", "PYTEST_PLUGINS")
                 if k in os.environ}
    saved_mod = sys.modules.get(lab)
    sys.modules[lab] = _proxy_module(lab, ref)
    _Current.session, _Current.package_dir = session, package_dir
    try:
        code = pytest.main(args, plugins=[plugin])
    finally:
        _Current.session, _Current.package_dir = None, None
        if saved_mod is not None:
            sys.modules[lab] = saved_mod
        else:
            sys.modules.pop(lab, None)
        os.environ.update(saved_env)
    if int(code) not in (0, 1):          # 0 all passed, 1 some failed; anything else is ours
        plugin.errors.append(f"pytest exited with status {int(code)}")
    return plugin
