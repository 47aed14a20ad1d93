"""A run that skips tests for want of bubblewrap or Chromium says so loudly."""

from __future__ import annotations

import subprocess
import sys

import pytest

from course.paths import ROOT

SKIPPING = '''
import pytest

def test_sandbox():
    pytest.skip("no sandbox here: bubblewrap (bwrap) is not installed")

def test_zygote():
    pytest.skip("the zygote needs bubblewrap as root")

def test_page():
    pytest.skip("chromium is not installed at /usr/bin/chromium")

def test_other():
    pytest.skip("needs a GPU")

def test_runs():
    assert True
'''


def _run(tmp_path, body, *args):
    for name in ("conftest.py", "background.py"):      # the conftest registers the plugin
        (tmp_path / name).write_text((ROOT / "tests" / name).read_text())
    (tmp_path / "test_inner.py").write_text(body)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-o", "addopts=", *args, str(tmp_path)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)


# `make test` runs the suite under xdist: the skips then reach the summary from the workers
@pytest.mark.parametrize("args", [(), ("-n", "2")], ids=["one-process", "xdist"])
def test_the_summary_counts_tests_skipped_for_each_missing_tool(tmp_path, args):
    out = _run(tmp_path, SKIPPING, *args).stdout
    assert "2 TESTS SKIPPED: BUBBLEWRAP IS MISSING" in out
    assert "apt-get install -y bubblewrap" in out
    assert "1 TESTS SKIPPED: CHROMIUM IS MISSING" in out
    assert "apt-get install -y chromium" in out


def test_a_run_with_nothing_missing_stays_quiet(tmp_path):
    out = _run(tmp_path, "def test_ok():\n    assert True\n").stdout
    assert "SKIPPED:" not in out and "1 passed" in out
