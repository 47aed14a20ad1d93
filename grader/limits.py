"""Every limit and default time of a grading run, defined once.

A hidden test states its own deadline in its ``grade`` marker; a public
check, and a hidden test that states none, gets :attr:`Limits.test_seconds`.
Within a test every call to the student's code has at most
:attr:`Limits.call_seconds`, and all calls of one submission together at
most :attr:`Limits.budget_seconds`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Limits"]


@dataclass(frozen=True)
class Limits:
    """Resource limits of one submission's worker and the deadlines around it."""

    mem_bytes: int = 2 << 30          # RLIMIT_AS: NumPy + SciPy need ~0.5 GiB of address space
    cpu_seconds: int = 60             # RLIMIT_CPU: the whole worker's life
    fsize_bytes: int = 4 << 20        # RLIMIT_FSIZE: caps the captured output file too
    nofile: int = 64                  # RLIMIT_NOFILE
    nproc: int = 48                   # RLIMIT_NPROC, enforced once the worker has its own uid
    tmp_bytes: int = 64 << 20         # the private /tmp
    start_seconds: float = 20.0       # interpreter start + the student's imports
    call_seconds: float = 10.0        # one call to the student's code
    test_seconds: float = 30.0        # one test, unless its marker says otherwise
    budget_seconds: float = 60.0      # wall time of all calls of one submission
    output_bytes: int = 20_000        # student output kept for feedback
    log_output_bytes: int = 4_000     # output of hidden tests kept in grader.log (instructor)
    max_restarts: int = 4             # fresh workers after a crash, per submission
