"""Write batch results into an nbgrader gradebook, so ``nbgrader export`` sees them.

nbgrader mirrors the grade cells that exist when a submission is added, so
the assignment, one pseudo-notebook (``<lab>_autograder``) and a grade cell
per results.json line are created first, then the submissions.  Scores go in
as ``auto_score`` with ``needs_manual_grade = False`` (a TA's manual score
still wins in nbgrader, by its design).
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any


def notebook_name(lab: str) -> str:
    return f"{lab}_autograder"


def cell_name(test: dict[str, Any]) -> str:
    """A stable grade-cell id for one results.json line: its number, e.g. 'test-2.14'."""
    return f"test-{test['number']}"


def _alembic_on_path() -> None:
    """A new gradebook shells out to ``alembic``: put this interpreter's bin/ first."""
    bindir = str(Path(sys.executable).parent)
    path = os.environ.get("PATH", "")
    if bindir not in path.split(os.pathsep):
        os.environ["PATH"] = bindir + os.pathsep + path


def write_gradebook(db_url: str, lab: str, results_by_student: dict[str, dict[str, Any]],
                    course_id: str = "default_course", assignment: str | None = None,
                    timestamps: Mapping[str, datetime | None] | None = None) -> int:
    """Write ``results_by_student`` ({student_id: results.json dict}); return the count written.

    ``assignment`` is the gradebook's assignment name (default: the lab's).
    ``timestamps`` gives each submission's hand-in time (naive UTC, as nbgrader's
    ``parse_utc`` returns it; ``None``: no timestamp, as nbgrader records a
    submission without ``timestamp.txt``); without it every submission is stamped
    now.  An existing assignment, its due date and existing students' names are
    left as they are.
    """
    from nbgrader.api import Gradebook

    _alembic_on_path()
    if not results_by_student:
        return 0
    # the union of lines, in the order the first complete result lists them
    lines = {}
    for res in results_by_student.values():
        for t in res.get("tests", []):
            lines.setdefault(cell_name(t), t)
    nb = notebook_name(lab)
    aid = assignment or lab
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S.%f %Z")
    with warnings.catch_warnings(), Gradebook(db_url, course_id=course_id) as gb:
        # nbgrader's own add_submission trips SQLAlchemy's autoflush warning
        # (harmless; the rows are written, as the read-back test shows)
        warnings.filterwarnings("ignore", message=".*not in session.*")
        gb.update_or_create_assignment(aid)
        gb.update_or_create_notebook(nb, aid)
        for name, t in lines.items():              # every grade cell before any submission
            gb.update_or_create_grade_cell(name, nb, aid, max_score=float(t["max_score"]),
                                           cell_type="code")
        for sid, res in sorted(results_by_student.items()):
            gb.update_or_create_student(sid)
            if timestamps is None:
                gb.update_or_create_submission(aid, sid, timestamp=now)
            elif timestamps.get(sid) is not None:
                gb.update_or_create_submission(aid, sid, timestamp=timestamps[sid])
            else:
                gb.update_or_create_submission(aid, sid)
            scored = {cell_name(t): float(t["score"]) for t in res.get("tests", [])}
            for name in lines:
                g = gb.find_grade(name, nb, aid, sid)
                g.auto_score = scored.get(name, 0.0)       # a missing line scores 0
                g.needs_manual_grade = False
            gb.db.commit()
    return len(results_by_student)
