"""What a grading run writes: results.json (Gradescope's autograder format),
feedback.md (for the student) and grader.log (for the instructor).

Only outcomes made by the trusted plugin go in the first two: test names
from our docstrings, fixed messages, and student output that has been
truncated.  The rules line (the no-inverse rule and what it costs) is made
here too, from the static check's findings and the worker's spy count.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .noinv import NoInvReport
    from .plugin import Outcome

OUTPUT_LIMIT = 8_000           # characters of any one text field shown to a student
SUMMARY_LIMIT = 20_000         # characters of the results' overall output
LISTED = 20                    # findings listed per kind
#: the stable id of the no-inverse rule's line (tests' ids: grader.plugin.stable_id)
RULES_ID = "rule/no-inverse"
#: the tag of a line one of whose calls ran out of time (scores.csv's note counts them)
TIMED_OUT = "timed-out"


def _clip(text: str, limit: int = OUTPUT_LIMIT) -> str:
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if len(text) <= limit:
        return text
    return text[:limit] + f"\n[... truncated, {len(text) - limit} more characters]\n"


#: what the worker's spy counts, in the student's words (see grader.sandbox.spy)
SPY_COUNTS = ("inv/pinv (also reached through a private module, a thread or an unwrapped "
              "function), a LAPACK inverse routine (getri, potri, trtri), or a solve whose "
              "right-hand side is the identity matrix outside a function that returns a "
              "covariance")
PENALTY_HEAD = ("Costs the inverse penalty: this rule costs {penalty:g} points, taken once "
                "however many findings there are. Solve with a factorisation instead "
                "(Cholesky or QR, then triangular solves):")
NO_CHARGE = "  (nothing is taken: the rest of the submission scored 0)"
REVIEW_HEAD = ("Flagged for review: no points are taken for these; an instructor will look "
               "at them, because they are ways to hide an inverse or to reach the grader:")
TAMPERED = ("the grader's inverse counter inside the sandbox was changed or bypassed while "
            "your code ran")


def rules_line(rep: NoInvReport, spy_calls: int, penalty: float, charge: bool) -> dict[str, Any]:
    """The results line of the no-inverse rule: ``-penalty`` when an inverse was found and
    ``charge`` (there is something to take it from), else 0; review flags cost nothing.

    ``spy_calls`` is the worker's count as :func:`grader.sandbox.spy.decode` reads it: the
    inverses it saw, plus the mark of a spy that was tampered with (a review flag).  Each
    finding is listed under what it does -- the penalty or a review -- in the output and,
    for programs, in ``extra_data`` (``{"penalty": [...], "review": [...]}``)."""
    from .sandbox.spy import decode

    calls, tampered = decode(spy_calls)
    found = [str(f) for f in rep.violations]
    if calls:
        # "at least one": the count is the worker's to set, so no number of it reaches the
        # student (issue 27: a counter advanced by hand carried a hidden input's digits)
        found.append(f"while your code ran, the worker saw at least one computation of an "
                     f"inverse: {SPY_COUNTS}")
    review = [str(f) for f in rep.review] + ([TAMPERED] if tampered else [])
    failed = bool(found) and charge
    lines = []
    if found:
        lines.append(PENALTY_HEAD.format(penalty=penalty))
        lines += [f"  [penalty] {x}" for x in found[:LISTED]]
        if len(found) > LISTED:
            lines.append(f"  ... and {len(found) - LISTED} more")
        if not charge:
            lines.append(NO_CHARGE)
    if review:
        lines.append(REVIEW_HEAD)
        lines += [f"  [review, no penalty] {x}" for x in review[:LISTED]]
        if len(review) > LISTED:
            lines.append(f"  ... and {len(review) - LISTED} more")
    if not lines:
        lines.append("No explicit inverse found.")
    return {
        "name": "No-inverse rule: no inv/pinv/pinvh, no np.matrix .I or ** -1, no LAPACK "
                "inverse, no solve against the identity",
        "score": -penalty if failed else 0.0,
        "max_score": 0.0,
        "status": "failed" if failed else "passed",
        "output": "\n".join(lines),
        "output_format": "text",
        "visibility": "visible",
        "tags": ["rule", "no-inv"] + (["review"] if review else []),
        "extra_data": {"id": RULES_ID, "penalty": found, "review": review, "charged": failed},
    }


def build_results(lab: str, outcomes: Iterable[Outcome], rules: dict[str, Any] | None,
                  summary: str, execution_time: float) -> dict[str, Any]:
    """The results.json dict: public checks (1.x), hidden tests (2.x), the rules line (3.1).

    ``number`` is only the line's place, for Gradescope's display; what names a line
    everywhere else (the gradebook's cell, grader.log) is ``extra_data["id"]``, the
    test's stable id (:func:`grader.plugin.stable_id`), which no other test's being added
    or removed can change.  ``extra_data["graded_at"]`` (UTC, ISO 8601) tells a gradebook
    which results are the newest, so it knows the suite's current lines."""
    outcomes = list(outcomes)
    tests = []
    public = sorted((o for o in outcomes if not o.hidden), key=lambda o: o.order)
    hidden = sorted((o for o in outcomes if o.hidden), key=lambda o: o.order)
    for group, items in ((1, public), (2, hidden)):
        for i, o in enumerate(items, 1):
            tests.append({
                "name": o.name,
                "number": f"{group}.{i}",
                "score": float(o.score),
                "max_score": float(o.points),
                "status": o.status,
                "output": _clip(o.output),
                "output_format": "text",
                "visibility": o.visibility,
                "tags": ["public" if group == 1 else "hidden"]
                        + ([TIMED_OUT] if o.timed_out else []),
                "extra_data": {"id": o.id or o.nodeid},
            })
    if rules is not None:
        tests.append(dict(rules, number="3.1"))
    total = sum(t["score"] for t in tests)
    max_score = sum(t["max_score"] for t in tests)
    return {
        "score": round(max(0.0, total), 6),
        "max_score": float(max_score),
        "execution_time": round(float(execution_time), 3),
        "output": _clip(summary, SUMMARY_LIMIT),
        "output_format": "text",
        "test_output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"lab": lab, "graded_at": datetime.now(UTC).isoformat()},
    }


def write_results(out_dir: Path, results: dict[str, Any]) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=2, ensure_ascii=False) + "\n")
    tmp.replace(path)                      # never a half-written file
    return path


def feedback_markdown(lab: str, results: dict[str, Any]) -> str:
    lines = [f"# Feedback: {lab}", "",
             f"**Score: {results['score']:g} / {results['max_score']:g}**", ""]
    if results.get("output"):
        lines += ["```text", results["output"].rstrip().replace("```", "'''"), "```", ""]
    sections = [("Public checks", "public"), ("Hidden tests", "hidden"), ("Rules", None)]
    for title, tag in sections:
        rows = [t for t in results["tests"]
                if (tag in t.get("tags", [])) or (tag is None and "rule" in t.get("tags", []))]
        rows = [t for t in rows if t.get("visibility") != "hidden"]
        if not rows:
            continue
        lines += [f"## {title}", ""]
        for t in rows:
            mark = "PASS" if t["status"] == "passed" else "FAIL"
            lines.append(f"- **{mark}** {t['name']} ({t['score']:g}/{t['max_score']:g})")
            if t.get("output") and (t["status"] != "passed" or "review" in t.get("tags", [])):
                for ln in t["output"].strip().splitlines()[:20]:
                    lines.append(f"  > {ln.replace('```', chr(39) * 3)}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def line_id(test: dict[str, Any]) -> str:
    """A results.json line's stable id (results written before ids existed: ``test-<number>``,
    the name their gradebook cells had)."""
    extra = test.get("extra_data")
    if isinstance(extra, dict) and isinstance(extra.get("id"), str) and extra["id"]:
        return extra["id"]
    return f"test-{test.get('number')}"


def _one_line(text: str) -> str:
    """``text`` on one log line: a newline in it can never start a line of its own."""
    return text.replace("\\", "\\\\").replace("\r", "\\r").replace("\n", "\\n")


def grader_log(events: Iterable[str], outcomes: Iterable[Outcome], review: Iterable[object],
               grader_errors: Iterable[str], tally: str, hidden_output: str,
               rules: dict[str, Any] | None = None) -> str:
    """Instructor-only detail: events, per-test times and stable ids (the ids of results.json
    and of the gradebook's cells), the reason of each failed test, the inverse penalty's
    findings and the review flags (from the rules line ``rules``), errors, hidden output."""
    lines = ["# grader log (instructor only)"]
    lines += [f"event: {e}" for e in events]
    for o in sorted(outcomes, key=lambda o: o.order):
        text = (f"{o.seconds:6.3f} s  {o.status:6s} {o.score:g}/{o.points:g}  "
                f"{o.id or o.nodeid}")
        if o.status != "passed" and o.output:
            text += f"  reason: {_one_line(o.output)}"
        if o.timed_out:
            text += "  (timed out)"
        lines.append(text + (f"  [{_one_line(o.instructor)}]" if o.instructor else ""))
    extra = (rules or {}).get("extra_data", {})
    if extra.get("penalty"):
        charged = (f"charged {-float(rules['score']):g} points" if extra.get("charged")
                   else "not charged (nothing to take it from)")
        lines.append(f"inverse penalty: {charged}")
        lines += [f"penalty: {_one_line(str(f))}" for f in extra["penalty"]]
    lines += [f"review: {f}" for f in review]
    lines += [f"grader error: {e}" for e in grader_errors]
    lines.append(tally)
    if hidden_output.strip():            # withheld from the student, kept for the instructor
        lines += ["", "student output during hidden tests (truncated):", hidden_output.rstrip()]
    return "\n".join(lines) + "\n"
