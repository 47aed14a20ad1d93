"""The worker's configuration and uids, built in one place from the Limits (no sandbox)."""

from __future__ import annotations

import pytest

from grader.limits import Limits
from grader.workers import next_uid, uid_range, worker_config


def test_uid_range_default_and_chosen(monkeypatch):
    monkeypatch.delenv("GRADER_UIDS", raising=False)
    assert uid_range() == range(60000, 65000)
    monkeypatch.setenv("GRADER_UIDS", "70000-70009")
    assert uid_range() == range(70000, 70010)
    assert {next_uid() for _ in range(50)} <= set(range(70000, 70010))


@pytest.mark.parametrize("bad", ["0-99", "70000", "a-b", "70010-70000", "999-2000"])
def test_uid_range_refuses_privileged_or_malformed(monkeypatch, bad):
    monkeypatch.setenv("GRADER_UIDS", bad)
    with pytest.raises(ValueError):
        uid_range()


def test_worker_config_comes_from_the_limits():
    limits = Limits(mem_bytes=123 << 20, cpu_seconds=7, fsize_bytes=1 << 20, nofile=9, nproc=5)
    cfg = worker_config(limits, "/sub", ("scipy.linalg",), uid=61234, tmp_bytes=1 << 20)
    assert (cfg.mem_bytes, cfg.cpu_seconds, cfg.fsize_bytes, cfg.nofile, cfg.nproc) == \
        (123 << 20, 7, 1 << 20, 9, 5)
    assert cfg.uid == 61234 and cfg.preimport == ("scipy.linalg",) and cfg.tmp_bytes == 1 << 20
    assert worker_config(limits, "/sub").nproc is None     # no uid of its own: no NPROC cap


def test_output_written_before_the_greeting_counts_as_import(tmp_path):
    """A worker may finish printing at import before the grader starts waiting for its
    greeting: what it printed since it started is still the import's (and shown)."""
    from grader.session import OutputLog

    log = OutputLog(tmp_path / "capture.txt")
    started = log.size()
    with open(log.capture, "a") as f:           # the worker's import, already done
        f.write("x" * 50)
    with log.span("import", start=started):
        pass
    with log.span("hidden"):
        with open(log.capture, "a") as f:
            f.write("y" * 5)
    assert log.spans == [("import", 0, 50), ("hidden", 50, 55)]
    assert log.text(("import",), 1000) == "x" * 50
    assert log.text(("import",), 10).startswith("x" * 10) and "40 more bytes" in \
        log.text(("import",), 10)
