"""Every limit and default time of a grading run, defined once.

A hidden test states its own deadline in its ``grade`` marker; a public
check, and a hidden test that states none, gets :attr:`Limits.test_seconds`.
Within a test every call to the student's code has at most
:attr:`Limits.call_seconds` (every frame sent or received in it, and every
reference callback it asks for, included), all calls of one submission
together at most :attr:`Limits.budget_seconds`, and the submission as a
whole -- its imports, restarts and calls, from its worker's first start --
at most :attr:`Limits.wall_seconds`.  Once the budget or the wall time is
spent, or the worker has been restarted :attr:`Limits.max_restarts` times,
every remaining call fails at once.  A batch job still grading one
submission after :attr:`Limits.job_seconds` is killed (:mod:`grader.batch`).

The ``RLIMIT_*`` limits are per process.  The limits on a worker's whole tree --
every process it starts, however it detaches -- are its cgroup's
(:mod:`grader.cgroups`): :attr:`Limits.tree_mem_bytes` of memory in total (swap
off), :attr:`Limits.tree_pids` tasks and one scheduling group's share of the CPUs
(:attr:`Limits.tree_cpus` sets a quota too).  Where no
cgroup can be had, :attr:`Limits.nproc_without_cgroup` processes stand in (so the
tree holds at most that many times ``mem_bytes``).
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
    wall_seconds: float = 120.0       # the whole submission: imports, restarts and calls
    job_seconds: float = 300.0        # a batch job on one submission, trusted side included
    callback_iters: int = 100_000     # most iterations a reference callback may be asked for
    tmp_inodes: int = 4_096           # files + folders the private /tmp may hold
    output_bytes: int = 20_000        # student output kept for feedback
    log_output_bytes: int = 4_000     # output of hidden tests kept in grader.log (instructor)
    max_restarts: int = 4             # fresh workers after a crash, per submission
    tree_mem_bytes: int = 2 << 30     # the worker's whole tree, resident + page cache + /tmp
    tree_pids: int = 64               # tasks (processes and threads) in the whole tree
    # CPUs the whole tree may use at once (a CFS quota), or None: no quota, the tree is
    # one scheduling group of the default weight -- a fair share however many processes
    # it runs.  A quota of exactly 1 CPU throttled an honest single-threaded worker (the
    # quota is handed to each CPU in slices): the red-team corpus's honest twin used 6.06
    # s of its 6 s call budget with it, 5.17 s without, under the same load.
    tree_cpus: float | None = None
    nproc_without_cgroup: int = 8     # RLIMIT_NPROC where no cgroup bounds the tree
