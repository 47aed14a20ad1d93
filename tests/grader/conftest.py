"""Fixtures for the grader's own tests (helpers live in helpers.py)."""

from __future__ import annotations

import pytest

from helpers import REF_NIS, PARTLY_WRONG, Listener, need_sandbox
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
