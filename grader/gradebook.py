"""Write batch results into an nbgrader gradebook, so ``nbgrader export`` sees them.

The assignment gets one pseudo-notebook (``<lab>_autograder``) and one grade
cell per results line, named by the line's stable id (``hidden/test_contract.py::
test_nis_scalar``, ``public/...``, ``rule/no-inverse``; see
:func:`grader.plugin.stable_id`), never by its place: adding a hidden test
mid-term renames no other cell.  Scores go in as ``auto_score`` with
``needs_manual_grade = False``; a TA's ``manual_score`` is never written here,
so it stays on the cell (the test) it was given to, and wins, as nbgrader intends.

nbgrader itself refuses to change a notebook's cells once it has submissions
(its ``SaveCells``), so the migration is done here, with nbgrader's own ORM
classes, whenever the suite's lines change:

* the current lines are those of the newest complete results (``graded_at``;
  a run with grader errors never decides them, so a suite that failed to
  collect removes nothing);
* a new test: a cell, and a grade row in every submission (a student graded
  before the test existed gets 0 there with ``needs_manual_grade`` set, and is
  listed as stale: regrade them with ``--force``);
* a removed test: its cell and grades are deleted, so no stale maximum is left;
  a TA's manual score on it is reported (:class:`Dropped`), never moved;
* a re-weighted test: the cell's maximum follows; a student graded at the old
  weight gets their fraction of the new one (a hidden test's score is points
  times the fraction it earned, grader.plugin) and is listed as stale.
"""

from __future__ import annotations

import hashlib
import os
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .report import line_id

__all__ = ["CELL_NAME_MAX", "Dropped", "GradebookWrite", "cell_name", "current_lines",
           "notebook_name", "write_gradebook"]

#: nbgrader's cell names are a String(128) column
CELL_NAME_MAX = 128


def notebook_name(lab: str) -> str:
    return f"{lab}_autograder"


def cell_name(test: dict[str, Any]) -> str:
    """The grade cell of one results.json line: its stable id, which the formgrader shows.

    An id longer than nbgrader's 128 characters keeps its first 111 and gains ``~`` and 16
    hex digits of its SHA-256, so two long ids never share a cell."""
    ident = line_id(test)
    if len(ident) <= CELL_NAME_MAX:
        return ident
    digest = hashlib.sha256(ident.encode("utf-8")).hexdigest()[:16]
    return f"{ident[:CELL_NAME_MAX - 17]}~{digest}"


@dataclass(frozen=True)
class Dropped:
    """A TA's manual score on a cell whose test left the suite (reported, never moved)."""

    student_id: str
    cell: str
    manual_score: float | None
    extra_credit: float | None


@dataclass
class GradebookWrite:
    """What :func:`write_gradebook` did: the submissions written and the migration."""

    written: int = 0
    added: list[str] = field(default_factory=list)          # cells of new tests
    removed: list[str] = field(default_factory=list)        # cells of tests gone
    reweighted: list[tuple[str, float, float]] = field(default_factory=list)  # (cell, old, new)
    dropped: list[Dropped] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)          # graded with another suite

    def lines(self) -> list[str]:
        """The batch summary's lines about the gradebook's cells (none when nothing changed)."""
        out = [f"gradebook: new test {c}: a cell for every student" for c in self.added]
        out += [f"gradebook: test {c} is no longer in the suite: its cell is removed"
                for c in self.removed]
        out += [f"gradebook: test {c} re-weighted {old:g} -> {new:g} points"
                for c, old, new in self.reweighted]
        out += [f"gradebook: {d.student_id}'s manual score {d.manual_score} (extra credit "
                f"{d.extra_credit}) on the removed test {d.cell} is dropped; enter it again on "
                "the test it belongs to" for d in self.dropped]
        if self.stale:
            out.append(f"gradebook: {len(self.stale)} student(s) were graded with another "
                       f"version of the suite (regrade them with --force): "
                       + ", ".join(self.stale))
        return out


def _alembic_on_path() -> None:
    """A new gradebook shells out to ``alembic``: put this interpreter's bin/ first."""
    bindir = str(Path(sys.executable).parent)
    path = os.environ.get("PATH", "")
    if bindir not in path.split(os.pathsep):
        os.environ["PATH"] = bindir + os.pathsep + path


def _layout(res: Mapping[str, Any]) -> dict[str, float]:
    """``{cell: max score}`` of one results dict."""
    return {cell_name(t): float(t["max_score"]) for t in res.get("tests", [])}


def current_lines(results_by_student: Mapping[str, Mapping[str, Any]]
                  ) -> dict[str, float] | None:
    """``{cell: max score}`` of the suite as it is now: the lines of the newest complete
    results (by ``extra_data.graded_at``; results from before it existed count as oldest),
    or ``None`` when no result is complete (every one has grader errors or no lines)."""
    complete = [r for r in results_by_student.values()
                if r.get("tests") and not (r.get("extra_data") or {}).get("grader_errors")]
    if not complete:
        return None
    newest = max(complete, key=lambda r: str((r.get("extra_data") or {}).get("graded_at", "")))
    return _layout(newest)


def _score(test: Mapping[str, Any] | None, max_now: float) -> tuple[float, bool]:
    """(auto_score, whether the line was graded as the cell now stands)."""
    if test is None:
        return 0.0, False                      # graded before this test existed
    score, old_max = float(test["score"]), float(test["max_score"])
    if old_max == max_now:
        return score, True
    if old_max > 0:
        return round(score * max_now / old_max, 6), False   # its fraction, at the new weight
    return 0.0, False


def write_gradebook(db_url: str, lab: str, results_by_student: dict[str, dict[str, Any]],
                    course_id: str = "default_course", assignment: str | None = None,
                    timestamps: Mapping[str, datetime | None] | None = None
                    ) -> GradebookWrite:
    """Write ``results_by_student`` ({student_id: results.json dict}) and migrate the cells.

    ``assignment`` is the gradebook's assignment name (default: the lab's).
    ``timestamps`` gives each submission's hand-in time (naive UTC, as nbgrader's
    ``parse_utc`` returns it; ``None``: no timestamp, as nbgrader records a
    submission without ``timestamp.txt``); without it every submission is stamped
    now.  An existing assignment, its due date and existing students' names are
    left as they are, and so is every manual score of a test still in the suite.
    """
    from nbgrader.api import Grade, Gradebook

    _alembic_on_path()
    done = GradebookWrite()
    if not results_by_student:
        return done
    lines = current_lines(results_by_student)
    nb = notebook_name(lab)
    aid = assignment or lab
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S.%f %Z")
    with warnings.catch_warnings(), Gradebook(db_url, course_id=course_id) as gb:
        # nbgrader's own add_submission trips SQLAlchemy's autoflush warning
        # (harmless; the rows are written, as the read-back test shows)
        warnings.filterwarnings("ignore", message=".*not in session.*")
        gb.update_or_create_assignment(aid)
        notebook = gb.update_or_create_notebook(nb, aid)
        cells = {c.name: c for c in notebook.grade_cells}
        if lines is None:                   # nothing complete: add what is seen, remove nothing
            lines = {name: c.max_score for name, c in cells.items()}
            for res in results_by_student.values():
                for name, top in _layout(res).items():
                    lines.setdefault(name, top)
        for name in sorted(set(cells) - set(lines)):
            cell = cells.pop(name)
            for g in list(cell.grades):
                if g.manual_score is not None or g.extra_credit is not None:
                    done.dropped.append(Dropped(g.student.id, name, g.manual_score,
                                                g.extra_credit))
                gb.db.delete(g)
            gb.db.delete(cell)
            done.removed.append(name)
        for name, top in lines.items():
            if name not in cells:
                done.added.append(name)
            elif cells[name].max_score != top:
                done.reweighted.append((name, cells[name].max_score, top))
            cells[name] = gb.update_or_create_grade_cell(name, nb, aid, max_score=top,
                                                         cell_type="code")
        gb.db.commit()
        # every submission of the notebook, written now or not, has a grade for every cell
        stale = set()
        for subnb in gb.notebook_submissions(nb, aid):
            have = {g.cell_id for g in subnb.grades}
            for cell in cells.values():
                if cell.id not in have:
                    gb.db.add(Grade(cell=cell, notebook=subnb, needs_manual_grade=True))
                    if subnb.student.id not in results_by_student:
                        stale.add(subnb.student.id)
        gb.db.commit()
        for sid, res in sorted(results_by_student.items()):
            gb.update_or_create_student(sid)
            if timestamps is None:
                gb.update_or_create_submission(aid, sid, timestamp=now)
            elif timestamps.get(sid) is not None:
                gb.update_or_create_submission(aid, sid, timestamp=timestamps[sid])
            else:
                gb.update_or_create_submission(aid, sid)
            graded = {cell_name(t): t for t in res.get("tests", [])}
            for name, top in lines.items():
                g = gb.find_grade(name, nb, aid, sid)
                g.auto_score, current = _score(graded.get(name), top)
                # a test this result never ran is nobody's grade yet: nbgrader's own flag
                g.needs_manual_grade = name not in graded
                if not current and graded:     # (no lines at all: a grader error's row)
                    stale.add(sid)
            gb.db.commit()
            done.written += 1
        done.stale = sorted(stale)
    return done
