"""What a student's call can do instead of answering, as exceptions of the trusted side.

Every one is a :class:`StudentFailure`, whose :meth:`~StudentFailure.short`
is the fixed, value-free note a student sees.  A raise inside the student's
code arrives as :class:`StudentRaised` -- and, for the names the protocol
lets become real (:data:`grader.sandbox.protocol.NEVER_REAL` excluded), as a
subclass of the real class too, so ``pytest.raises(ValueError)`` and
``except np.linalg.LinAlgError`` work on it in a test.
"""

from __future__ import annotations

from .sandbox.protocol import EXCEPTION_NAMES, NEVER_REAL, exception_class

__all__ = ["loggable", "StudentFailure", "StudentRaised", "StudentTimeout", "StudentCrashed",
           "StudentImportFailed", "StudentMissing", "BadAnswer", "BudgetExhausted", "RAISED",
           "raised"]


def loggable(text: str, limit: int = 300) -> str:
    """Student-originated ``text`` as one line of grader.log: every character that is
    not printable (newlines, carriage returns, tabs, the Unicode line and paragraph
    separators, terminal escapes) written as its Python escape, then cut to ``limit``
    characters.  An exception message with a newline in it cannot forge a log line
    ("passed", "review:", "grader error:") this way."""
    if not isinstance(text, str):
        text = str(text)
    out = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text[:limit * 4])
    return out if len(out) <= limit else out[:limit] + "..."


class StudentFailure(Exception):
    """Base of everything a student's call can do instead of answering."""

    kind = "failed"                       # for the instructor's log
    note = "your code failed"             # for the student: fixed, never a value

    def short(self) -> str:
        return self.note


class StudentRaised(StudentFailure):
    """The student's function raised; ``exc_name`` is the nearest known class."""

    kind = "raised"
    exc_name = "Exception"

    def short(self) -> str:
        return f"your code raised {self.exc_name}"


class StudentTimeout(StudentFailure):
    kind, note = "timed out", "your code did not finish in time"


class StudentCrashed(StudentFailure):
    kind, note = "crashed", "the process running your code died"


class StudentImportFailed(StudentFailure):
    kind, note = "import failed", "your package could not be imported"


class StudentMissing(StudentFailure):
    kind, note = "missing", "the function is missing from your package"


class BadAnswer(StudentFailure):
    kind, note = ("unreadable answer",
                  "your function returned something that is not plain numbers or arrays")


class BudgetExhausted(StudentFailure):
    kind, note = "budget exhausted", "the time budget for the whole submission was used up"


def _raised_classes() -> dict[str, type[StudentRaised]]:
    out: dict[str, type[StudentRaised]] = {}
    for name in (*EXCEPTION_NAMES, "BaseException"):
        real = exception_class(name)
        bases: tuple[type, ...] = (StudentRaised,)
        if real is not None and name not in NEVER_REAL:
            bases += (real,)
        out[name] = type(f"Student{name}", bases, {"exc_name": name})
    return out


#: exception name -> the class a student's raise of it becomes here
RAISED: dict[str, type[StudentRaised]] = _raised_classes()


def raised(name: str, msg: str) -> StudentRaised:
    """The exception to raise here for a student's ``name`` (unknown names: ``Exception``)."""
    return RAISED.get(name, RAISED["Exception"])(loggable(msg, 300))
