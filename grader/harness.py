"""What a hidden test is written with.

A hidden test reads like a spec::

    @pytest.mark.grade(points=2, timeout=5, fail="nis() on the 2 cm claim: value wrong")
    def test_two_cm_claim(student, ref):
        \"\"\"nis(): the 2 cm claim -- 0.40 m against sigma = 2 cm -- is 400\"\"\"
        expect_scalar(student.nis(0.40, 0.02 ** 2), ref.nis(0.40, 0.02 ** 2))

The docstring's first paragraph (on one line) is the test's name in
``results.json``; ``fail`` is the only
text a student sees when it fails (plus a harness-made note such as "shape
wrong" or "your code raised ValueError", which never carries a value); the
marker is read by :class:`grader.plugin.GradeSpec`.  ``student`` calls the
sandboxed worker; ``ref`` is the reference module in this trusted process.
``credit.part(weight, ok, message)`` gives partial credit inside one test.
``FnRef("ref", "huber_weight")`` passes a function by name: the reference's
(answered over the channel) or the student's own (``"student"``).

Every ``expect_*`` helper first coerces what came back (already plain data,
see :mod:`grader.sandbox.channel`) and checks type, shape and finiteness,
and only then compares values.
"""

from __future__ import annotations

import hashlib
import zlib
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .failures import StudentFailure, StudentRaised
from .sandbox.channel import FnRef

__all__ = ["FnRef", "Mismatch", "Credit", "student_seed", "content_digest", "rng_for",
           "as_float", "as_array", "as_tuple", "first", "expect_scalar", "expect_array",
           "expect_answer", "expect_bool", "expect_raises"]


class Mismatch(AssertionError):
    """A check failed; ``note`` is safe to show (it names no value)."""

    def __init__(self, note: str) -> None:
        super().__init__(note)
        self.note = note


class Credit:
    """Partial credit inside one test: weighted parts, each pass or fail.

    Every part is scored whatever the student's code does in it: a raise, a
    timeout, a crash or an answer of the wrong type is a failed part with its
    own note (:meth:`failed_messages`), and the next part still runs.  The
    test's fraction is over all its parts.
    """

    def __init__(self) -> None:
        self.parts: list[tuple[float, bool, str]] = []

    def part(self, weight: float, ok: bool | Callable[[], Any], message: str) -> bool:
        """Record one part; ``ok`` may be a bool or a zero-argument check.

        A check fails on an ``AssertionError`` (a :class:`Mismatch` adds its
        note) or a :class:`~grader.failures.StudentFailure` (its fixed note:
        "your code raised ValueError", "did not finish in time" ...).  Any other
        exception is the grader's own and propagates.
        """
        note = ""
        if callable(ok):
            try:
                ok()
                ok = True
            except StudentFailure as exc:
                ok, note = False, exc.short()
            except Mismatch as exc:
                ok, note = False, "" if exc.note.endswith("value wrong") else exc.note
            except AssertionError:
                ok = False
        text = str(message) + (f" ({note})" if note and note not in message else "")
        self.parts.append((float(weight), bool(ok), text))
        return bool(ok)

    def fraction(self) -> float | None:
        total = sum(w for w, _, _ in self.parts)
        if total == 0:
            return None
        return sum(w for w, ok, _ in self.parts if ok) / total

    def failed_messages(self) -> list[str]:
        return [m for _, ok, m in self.parts if not ok]


def content_digest(sources: Mapping[str, str]) -> str:
    """A digest of a submission's files (path and bytes of each, in path order).

    The same files give the same digest wherever and whenever they are graded;
    any change to any file (a renamed one too, one byte that is not UTF-8 too) gives
    another.  The bytes are the file's own (``SourceText.raw``, as intake reads
    them); a plain string stands for its UTF-8 encoding (lone surrogates kept as
    they are, so no two strings share an encoding).
    """
    h = hashlib.sha256()
    for rel in sorted(sources):
        text = sources[rel]
        raw = getattr(text, "raw", None)
        data = raw if isinstance(raw, bytes) else text.encode("utf-8", "surrogatepass")
        h.update(f"{len(rel)}:{rel}:{len(data)}:".encode("utf-8", "surrogatepass") + data)
    return h.hexdigest()


def student_seed(lab: str, student_id: str, content: str = "") -> int:
    """The seed of a submission's randomised tests: from the student and the submission's files.

    ``content`` is :func:`content_digest` of the submission.  Two students never
    share inputs (answers cannot be passed on), a re-grade of the same files is
    reproducible, and changed code meets new inputs (answers learned from one
    submission's hidden tests are worthless to the next).
    """
    h = hashlib.sha256(f"uncertainty-course:{lab}:{student_id}:{content}".encode()).digest()
    return int.from_bytes(h[:8], "big")


def rng_for(seed: int, test_name: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(test_name.encode())])


# --------------------------------------------------------------------------
# coercion and comparison
# --------------------------------------------------------------------------

def as_float(got: Any, what: str = "value") -> float:
    """A real, finite number (Python or NumPy scalar, or a size-1 array)."""
    if isinstance(got, (bool, np.bool_)):
        raise Mismatch(f"{what}: a bool where a number was expected")
    if isinstance(got, np.ndarray):
        if got.size != 1:
            raise Mismatch(f"{what}: an array where a single number was expected")
        got = got.reshape(())[()]
    if not isinstance(got, (int, float, np.integer, np.floating)):
        raise Mismatch(f"{what}: not a number")
    v = float(got)
    if not np.isfinite(v):
        raise Mismatch(f"{what}: not finite")
    return v


def as_array(got: Any, shape: tuple[int, ...] | None = None, what: str = "value",
             kind: str = "f", strict: bool = False) -> np.ndarray:
    """A finite ndarray of the expected shape; ``kind`` 'f' float, 'b' bool, 'i' int.

    A list or tuple of numbers is accepted as the array it spells, except with
    ``strict`` (the contract tests, which alone charge the transfer type: the
    docstrings promise NumPy arrays).
    """
    if isinstance(got, (list, tuple)) and strict:
        raise Mismatch(f"{what}: a list where a NumPy array was expected (return np.ndarray)")
    if isinstance(got, (list, tuple)):
        try:
            got = np.asarray(got)
        except ValueError:
            raise Mismatch(f"{what}: ragged, not an array") from None
    if not isinstance(got, np.ndarray) or type(got) is not np.ndarray:
        raise Mismatch(f"{what}: not an array")
    if shape is not None and tuple(got.shape) != tuple(shape):
        raise Mismatch(f"{what}: shape wrong")
    if kind == "b":
        if got.dtype.kind != "b":
            raise Mismatch(f"{what}: dtype wrong (expected bool)")
        return got.astype(bool)
    if kind == "i":
        if got.dtype.kind not in "iu":
            raise Mismatch(f"{what}: dtype wrong (expected integers)")
        return got.astype(np.int64)
    if strict and got.dtype != np.float64:
        raise Mismatch(f"{what}: dtype wrong (expected float64)")
    if got.dtype.kind not in "fiu":
        raise Mismatch(f"{what}: dtype wrong (expected floats)")
    a = got.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise Mismatch(f"{what}: contains NaN or infinity")
    return a


def as_tuple(got: Any, n: int, what: str = "result") -> tuple[Any, ...]:
    if not isinstance(got, (tuple, list)) or len(got) != n:
        raise Mismatch(f"{what}: expected a tuple of {n} values")
    return tuple(got)


def first(got: Any, n: int = 2, what: str = "result") -> Any:
    """The first element of an n-tuple answer (e.g. x_hat of (x_hat, P_hat))."""
    return as_tuple(got, n, what)[0]


def expect_scalar(got: Any, expected: Any, rtol: float = 1e-9, atol: float = 0.0,
                  what: str = "value") -> float:
    v = as_float(got, what)
    e = float(expected)
    if not abs(v - e) <= atol + rtol * abs(e):
        raise Mismatch(f"{what}: value wrong")
    return v


def expect_array(got: Any, expected: Any, rtol: float = 1e-9, atol: float = 0.0,
                 what: str = "value", kind: str = "f") -> np.ndarray:
    expected = np.asarray(expected)
    a = as_array(got, expected.shape, what, kind)
    if kind == "b" or kind == "i":
        if not np.array_equal(a, expected):
            raise Mismatch(f"{what}: value wrong")
        return a
    if not np.allclose(a, expected.astype(float), rtol=rtol, atol=atol):
        raise Mismatch(f"{what}: value wrong")
    return a


def expect_answer(got: Any, shape: tuple[int, ...] = (), what: str = "answer") -> Any:
    """A valid call's answer, judged only as an answer: finite numbers of the right shape.

    A raise-test asks this of the valid call beside the invalid one (a function
    that raises on everything has rejected nothing) and never its value, which
    the value tests charge.  ``shape=()`` is one number.
    """
    if shape == ():
        return as_float(got, what)
    return as_array(got, shape, what)


def expect_bool(got: Any, expected: Any, what: str = "verdict") -> bool:
    if not isinstance(got, (bool, np.bool_)):
        raise Mismatch(f"{what}: not a bool")
    if bool(got) != bool(expected):
        raise Mismatch(f"{what}: wrong")
    return bool(got)


def expect_raises(exc_class: type[BaseException], call: Callable[..., Any], *args: Any,
                  what: str = "call", **kwargs: Any) -> None:
    """The student's call must raise ``exc_class`` (e.g. LinAlgError)."""
    try:
        call(*args, **kwargs)
    except exc_class:
        return
    except StudentRaised as exc:
        raise Mismatch(f"{what}: raised {exc.exc_name}, not {exc_class.__name__}") from None
    except StudentFailure:
        raise
    raise Mismatch(f"{what}: returned instead of raising {exc_class.__name__}")
