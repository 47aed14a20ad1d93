"""What a hidden test is written with.

A hidden test reads like a spec::

    @spec(points=2, timeout=5, fail="nis() on the 2 cm claim: value wrong")
    def test_two_cm_claim(student, ref):
        \"\"\"nis(): the 2 cm claim -- 0.40 m against sigma = 2 cm -- is 400\"\"\"
        expect_scalar(student.nis(0.40, 0.02 ** 2), ref.nis(0.40, 0.02 ** 2))

The docstring is the test's name in ``results.json``; ``fail`` is the only
text a student sees when it fails (plus a harness-made note such as "shape
wrong" or "your code raised ValueError", which never carries a value).
``student`` calls the sandboxed worker; ``ref`` is the reference module in
this trusted process.  ``credit.part(weight, ok, message)`` gives partial
credit inside one test.

Every ``expect_*`` helper first coerces what came back (already plain data,
see :mod:`grader.channel`) and checks type, shape and finiteness, and only
then compares values.
"""

from __future__ import annotations

import hashlib
import zlib

import numpy as np

VISIBILITIES = ("hidden", "after_due_date", "after_published", "visible")


def spec(points, fail, timeout=10.0, visibility=None):
    """Attach grading metadata to a hidden test function."""
    if points <= 0:
        raise ValueError("a hidden test must be worth something")
    if visibility is not None and visibility not in VISIBILITIES:
        raise ValueError(f"visibility must be one of {VISIBILITIES}")

    def mark(fn):
        if not (fn.__doc__ or "").strip():
            raise ValueError(f"{fn.__name__}: a hidden test needs a docstring (its name)")
        fn._grader_spec = {"points": float(points), "fail": str(fail),
                           "timeout": float(timeout), "visibility": visibility}
        return fn

    return mark


class Mismatch(AssertionError):
    """A check failed; ``note`` is safe to show (it names no value)."""

    def __init__(self, note):
        super().__init__(note)
        self.note = note


class Credit:
    """Partial credit inside one test: weighted parts, each pass or fail."""

    def __init__(self):
        self.parts: list[tuple[float, bool, str]] = []

    def part(self, weight, ok, message):
        """Record one part; ``ok`` may be a bool or a zero-argument check."""
        if callable(ok):
            try:
                ok()
                ok = True
            except AssertionError:
                ok = False
        self.parts.append((float(weight), bool(ok), str(message)))
        return bool(ok)

    def fraction(self):
        total = sum(w for w, _, _ in self.parts)
        if total == 0:
            return None
        return sum(w for w, ok, _ in self.parts if ok) / total

    def failed_messages(self):
        return [m for _, ok, m in self.parts if not ok]


def student_seed(lab: str, student_id: str) -> int:
    """The per-student seed: answers to randomised tests cannot be shared."""
    h = hashlib.sha256(f"uncertainty-course:{lab}:{student_id}".encode()).digest()
    return int.from_bytes(h[:8], "big")


def rng_for(seed: int, test_name: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(test_name.encode())])


# --------------------------------------------------------------------------
# coercion and comparison
# --------------------------------------------------------------------------

def as_float(got, what="value"):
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


def as_array(got, shape=None, what="value", kind="f"):
    """A finite ndarray of the expected shape; ``kind`` 'f' float, 'b' bool, 'i' int."""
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
    if got.dtype.kind not in "fiu":
        raise Mismatch(f"{what}: dtype wrong (expected floats)")
    a = got.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise Mismatch(f"{what}: contains NaN or infinity")
    return a


def as_tuple(got, n, what="result"):
    if not isinstance(got, (tuple, list)) or len(got) != n:
        raise Mismatch(f"{what}: expected a tuple of {n} values")
    return tuple(got)


def first(got, n=2, what="result"):
    """The first element of an n-tuple answer (e.g. x_hat of (x_hat, P_hat))."""
    return as_tuple(got, n, what)[0]


def expect_scalar(got, expected, rtol=1e-9, atol=0.0, what="value"):
    v = as_float(got, what)
    e = float(expected)
    if not abs(v - e) <= atol + rtol * abs(e):
        raise Mismatch(f"{what}: value wrong")
    return v


def expect_array(got, expected, rtol=1e-9, atol=0.0, what="value", kind="f"):
    expected = np.asarray(expected)
    a = as_array(got, expected.shape, what, kind)
    if kind == "b" or kind == "i":
        if not np.array_equal(a, expected):
            raise Mismatch(f"{what}: value wrong")
        return a
    if not np.allclose(a, expected.astype(float), rtol=rtol, atol=atol):
        raise Mismatch(f"{what}: value wrong")
    return a


def expect_bool(got, expected, what="verdict"):
    if not isinstance(got, (bool, np.bool_)):
        raise Mismatch(f"{what}: not a bool")
    if bool(got) != bool(expected):
        raise Mismatch(f"{what}: wrong")
    return bool(got)


def expect_raises(exc_class, call, *args, what="call", **kwargs):
    """The student's call must raise ``exc_class`` (e.g. LinAlgError)."""
    from .proxy import StudentRaised, StudentFailure
    try:
        call(*args, **kwargs)
    except exc_class:
        return
    except StudentRaised as exc:
        raise Mismatch(f"{what}: raised {exc.exc_name}, not {exc_class.__name__}") from None
    except StudentFailure:
        raise
    raise Mismatch(f"{what}: returned instead of raising {exc_class.__name__}")
