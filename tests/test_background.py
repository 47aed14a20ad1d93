"""The background-jobs plugin (tests/background.py): what its docstring promises."""

from __future__ import annotations

import sys
import time
import uuid
from pathlib import Path

import pytest
from background import Command, Job, _scheduler

pytest_plugins = ["pytester"]


def _job(code: str, timeout: float = 60.0, **kw) -> Job:
    def prepare(scratch):
        (scratch / "input.txt").write_text("prepared")
        return Command([sys.executable, "-c", code], cwd=scratch, timeout=timeout)
    return Job(f"test job {uuid.uuid4()}", prepare, **kw)


def test_a_job_nobody_started_runs_when_its_result_is_asked_for():
    job = _job("import sys; print(open('input.txt').read()); sys.exit(3)")
    done = job.result()
    assert (done.returncode, done.stdout.strip()) == (3, "prepared")
    assert job.result() is done                       # once, not again


def test_the_scheduler_runs_jobs_before_anyone_asks():
    job = _job("print('ran')")
    _scheduler([job])
    assert job._done.wait(60), "the scheduled job did not finish"
    assert job.result().stdout.strip() == "ran"


def test_a_job_past_its_timeout_is_killed_and_says_so():
    t = time.perf_counter()
    done = _job("import time; time.sleep(60)", timeout=0.5).result()
    assert time.perf_counter() - t < 30
    assert done.returncode != 0 and "killed after 0.5 s" in done.stderr


def test_two_jobs_cannot_share_a_name():
    job = _job("pass")
    with pytest.raises(ValueError, match="two background jobs"):
        Job(job.name, job.prepare)


def _with_plugin(pytester, monkeypatch) -> None:
    pytester.makeconftest('pytest_plugins = ("background",)\n')
    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).parent))


# The inner runs are subprocesses: in process, their session's end would stop this
# session's background jobs.
def test_marked_tests_run_last_with_their_job_started_at_collection(pytester, monkeypatch):
    _with_plugin(pytester, monkeypatch)
    pytester.makepyfile(test_demo='''
import sys
import pytest
from background import Command, Job

JOB = Job("demo", lambda s: Command([sys.executable, "-c", "print(42)"]))

@pytest.mark.background("demo")
def test_waits():
    assert JOB._claimed          # the plugin took it before this test asked
    assert JOB.result().stdout.strip() == "42"

def test_plain():
    pass

def test_zz():
    pass
''')
    result = pytester.runpytest_subprocess("-v", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=3)
    names = [ln.split("::")[1].split()[0] for ln in result.outlines if "::test_" in ln]
    assert names[-1] == "test_waits", names


def test_an_unknown_job_name_is_a_usage_error(pytester, monkeypatch):
    _with_plugin(pytester, monkeypatch)
    pytester.makepyfile(test_bad='''
import pytest

@pytest.mark.background("no such job")
def test_x():
    pass
''')
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "unknown jobs" in "\\n".join(result.errlines + result.outlines)
