"""Fixtures for the grader's own tests (helpers live in helpers.py)."""

from __future__ import annotations

import os

import pytest
from helpers import FAST, need_sandbox

from course.labs import lab


@pytest.fixture(scope="session", autouse=True)
def own_cache_and_uids(tmp_path_factory):
    """This test session's own reference-answer folder (grader.reference) and worker uids
    (grader.workers.uid_range), so that a process another session's grader left on this
    machine is never taken for one of ours.  The CLI and batch jobs the tests start
    inherit both."""
    first = 200_000 + (os.getpid() % 10_000) * 100
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GRADER_CACHE", str(tmp_path_factory.mktemp("reference-cache")))
        mp.setenv("GRADER_UIDS", f"{first}-{first + 99}")
        yield


@pytest.fixture(scope="session")
def sandbox():
    need_sandbox()


@pytest.fixture(scope="session")
def zygote(sandbox):
    """A warm sandbox as a batch job keeps one (root only)."""
    from grader.launch import zygote_possible
    from grader.workers import Zygote
    if not zygote_possible():
        pytest.skip("the zygote needs bubblewrap as root")
    z = Zygote(limits=FAST, preimport=lab("nis_lab").preimport).start()
    yield z
    z.close()


@pytest.fixture(params=["fresh", "zygote"])
def mode(request):
    """Grade in a fresh sandbox per submission, or forked from a warm zygote."""
    if request.param == "zygote":
        return request.getfixturevalue("zygote")
    request.getfixturevalue("sandbox")
    return None
