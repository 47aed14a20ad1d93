"""Fixtures for the grader's own tests (helpers live in helpers.py)."""

from __future__ import annotations

import pytest

from helpers import FAST, REF_NIS, PARTLY_WRONG, Listener, need_sandbox
from grader.selftest import make_stub


@pytest.fixture(scope="session")
def sandbox():
    need_sandbox()


@pytest.fixture(scope="session")
def stub_source(tmp_path_factory):
    d = make_stub(REF_NIS.parent, tmp_path_factory.mktemp("stub"), "nis_lab")
    return (d / "nis_lab" / "__init__.py").read_text()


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
    from grader.sandbox import Zygote, zygote_possible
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
