"""results.json (Gradescope's autograder format) and feedback.md.

Only outcomes made by the trusted plugin go in here: test names from our
docstrings, fixed messages, and student output that has been truncated.
"""

from __future__ import annotations

import json
from pathlib import Path

OUTPUT_LIMIT = 8_000           # characters of any one text field shown to a student


def _clip(text: str, limit=OUTPUT_LIMIT) -> str:
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if len(text) <= limit:
        return text
    return text[:limit] + f"\n[... truncated, {len(text) - limit} more characters]\n"


def build_results(lab, outcomes, noinv_line, summary, execution_time):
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
                "tags": ["public" if group == 1 else "hidden"],
            })
    if noinv_line is not None:
        tests.append(dict(noinv_line, number="3.1"))
    total = sum(t["score"] for t in tests)
    max_score = sum(t["max_score"] for t in tests)
    return {
        "score": round(max(0.0, total), 6),
        "max_score": float(max_score),
        "execution_time": round(float(execution_time), 3),
        "output": _clip(summary, 20_000),
        "output_format": "text",
        "test_output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"lab": lab},
    }


def write_results(out_dir: Path, results: dict) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=2, ensure_ascii=False) + "\n")
    tmp.replace(path)                      # never a half-written file
    return path


def feedback_markdown(lab, results: dict) -> str:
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
            if t.get("output") and t["status"] != "passed":
                for ln in t["output"].strip().splitlines()[:20]:
                    lines.append(f"  > {ln.replace('```', chr(39) * 3)}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
