"""Fixtures for the grader's own tests (helpers live in helpers.py)."""

from __future__ import annotations

import pytest
from helpers import FAST, PARTLY_WRONG, REF_NIS, Listener, need_sandbox

from course.labs.stubs import generate


@pytest.fixture(scope="session")
def sandbox():
    need_sandbox()


@pytest.fixture(scope="session")
def stub_source():
    """nis_lab's student stub, as the course's generator makes it."""
    return generate("nis_lab")["__init__.py"]


@pytest.fixture(scope="session")
def partly_source():
    return REF_NIS.read_text() + PARTLY_WRONG


@pytest.fixture(scope="session")
def listener():
    lst = Listener()
    yield lst
    lst.close()


@pytest.fixture(scope="session")
def zygote(sandbox):
    """A warm sandbox as a batch job keeps one (root only)."""
    from grader.launch import zygote_possible
    from grader.workers import Zygote
    if not zygote_possible():
        pytest.skip("the zygote needs bubblewrap as root")
    z = Zygote(limits=FAST, preimport=("scipy.stats",)).start()
    yield z
    z.close()


@pytest.fixture(params=["fresh", "zygote"])
def mode(request):
    """Grade in a fresh sandbox per submission, or forked from a warm zygote."""
    if request.param == "zygote":
        return request.getfixturevalue("zygote")
    request.getfixturevalue("sandbox")
    return None
