"""Long subprocess checks, started in the background as soon as collection ends.

A handful of tests each wait on one long subprocess -- a second Sphinx pass,
a chapter executed again, every figure rendered again, small books built --
and while they wait the pytest process is idle and the machine's other core
has nothing to do.  Such a test declares its subprocess as a :class:`Job` at
module level and carries ``@pytest.mark.background("<job name>")``.  When a
run selects it, this plugin (registered in ``tests/conftest.py``):

* moves the marked tests to the end of the run, so the rest of the suite
  runs while their jobs do;
* starts the selected jobs right after collection, longest first, at most
  :data:`SLOTS` at a time, each in a scratch folder of its own;
* kills whatever is still running when the session ends, and removes the
  scratch folders.

The test then calls ``JOB.result()``, which waits for its job and returns a
:class:`Finished` (the process's exit status and output, and its scratch
folder).  A job nobody started -- the test run on its own, or the plugin
disabled -- runs when ``result()`` asks for it, so each test still runs
alone exactly as it would without the plugin.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

__all__ = ["Command", "Finished", "Job", "SLOTS"]

#: Background jobs at once: one per core the pytest process leaves free.
SLOTS = max(1, (os.cpu_count() or 1) - 1)


@dataclass(frozen=True)
class Command:
    """What to run: ``argv`` in ``cwd`` with ``env`` (``None``: the test's environment)."""

    argv: list[str]
    cwd: Path | None = None
    env: dict[str, str] | None = None
    timeout: float = 900.0


@dataclass(frozen=True)
class Finished:
    """A job's outcome: as ``subprocess.CompletedProcess``, plus where it ran."""

    returncode: int
    stdout: str
    stderr: str
    scratch: Path


@dataclass(eq=False)
class Job:
    """One long subprocess a test needs; ``prepare(scratch)`` writes its inputs there and
    returns the :class:`Command`.  ``weight`` orders the starts (heaviest first)."""

    name: str
    prepare: Callable[[Path], Command]
    weight: float = 1.0
    _done: threading.Event = field(default_factory=threading.Event, repr=False)
    _claim: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _claimed: bool = field(default=False, repr=False)
    _proc: subprocess.Popen | None = field(default=None, repr=False)
    _outcome: Finished | BaseException | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.name in _REGISTRY and _REGISTRY[self.name] is not self:
            raise ValueError(f"two background jobs are called {self.name!r}")
        _REGISTRY[self.name] = self

    def _take(self) -> bool:
        """True for the one caller that gets to run the job (the scheduler or the test)."""
        with self._claim:
            if self._claimed:
                return False
            self._claimed = True
            return True

    def _run(self) -> None:
        scratch = Path(tempfile.mkdtemp(prefix=f"bg-{self.name}-"))
        _SCRATCH.append(scratch)
        try:
            cmd = self.prepare(scratch)
            with open(scratch / ".stdout", "w+") as out, open(scratch / ".stderr", "w+") as err:
                self._proc = subprocess.Popen(cmd.argv, cwd=cmd.cwd, env=cmd.env, stdout=out,
                                              stderr=err, text=True, start_new_session=True)
                try:
                    code = self._proc.wait(timeout=cmd.timeout)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
                    code = self._proc.wait()
                    err.write(f"\n[background] {self.name} killed after {cmd.timeout:g} s\n")
                out.seek(0)
                err.seek(0)
                self._outcome = Finished(code, out.read(), err.read(), scratch)
        except BaseException as exc:          # handed to the test, which reports it
            self._outcome = exc
        finally:
            self._done.set()

    def result(self) -> Finished:
        """Wait for the job (running it now if nothing started it) and return its outcome."""
        if self._take():
            self._run()
        self._done.wait()
        if isinstance(self._outcome, BaseException):
            raise self._outcome
        assert self._outcome is not None
        return self._outcome

    def _stop(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()


_REGISTRY: dict[str, Job] = {}
_SCRATCH: list[Path] = []


def _selected(items) -> list[Job]:
    names = {m.args[0] for item in items for m in item.iter_markers("background")}
    unknown = names - _REGISTRY.keys()
    if unknown:
        raise pytest.UsageError(f"@pytest.mark.background names unknown jobs: {sorted(unknown)}")
    return sorted((_REGISTRY[n] for n in names), key=lambda j: -j.weight)


def _scheduler(jobs: list[Job]) -> None:
    queue = list(jobs)
    lock = threading.Lock()

    def slot() -> None:
        while True:
            with lock:
                if not queue:
                    return
                job = queue.pop(0)
            if job._take():
                job._run()

    for _ in range(min(SLOTS, len(jobs))):
        threading.Thread(target=slot, daemon=True, name="background-jobs").start()


# ---------------------------------------------------------------- the plugin's hooks

def pytest_configure(config) -> None:
    config.addinivalue_line(
        "markers", "background(job): the test waits on a background Job (tests/background.py)")


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(session, config, items) -> None:
    marked = [i for i in items if i.get_closest_marker("background")]
    if not marked:
        return
    rest = [i for i in items if not i.get_closest_marker("background")]
    # Alone, the marked tests go last, so the rest of the suite runs while their jobs do;
    # under xdist their jobs start only when asked, so they go first, to start early.
    items[:] = marked + rest if hasattr(config, "workerinput") else rest + marked


def pytest_collection_finish(session) -> None:
    if session.config.option.collectonly:
        return
    jobs = _selected(session.items)
    # An xdist worker collects every test but runs only those it is sent, so it cannot
    # know which jobs it will need: there each job runs when its test asks (the other
    # workers keep the cores busy meanwhile).
    if jobs and not hasattr(session.config, "workerinput"):
        _scheduler(jobs)


def pytest_sessionfinish(session, exitstatus) -> None:
    for job in _REGISTRY.values():
        job._stop()
    for d in _SCRATCH:
        shutil.rmtree(d, ignore_errors=True)
