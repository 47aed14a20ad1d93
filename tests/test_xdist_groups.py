"""Under `make test` (pytest-xdist, --dist loadgroup) the sandbox tests share one worker.

``tests/conftest.py`` gives every test that grades in a sandbox the xdist group
``sandbox``; a test that already names its own group keeps it; nothing else is
grouped.  Checked on the real suite's collection (the hook as pytest calls it).
"""

from __future__ import annotations

import subprocess
import sys

from course.paths import ROOT

# Collect the real suite in a subprocess with the hook applied, and print each test's group.
PROBE = r'''
import sys, pytest

class Groups:
    def pytest_collection_finish(self, session):
        for item in session.items:
            mark = item.get_closest_marker("xdist_group")
            name = (mark.args[0] if mark.args else mark.kwargs.get("name")) if mark else "-"
            print("GROUP", name, item.nodeid)

sys.exit(pytest.main(["--collect-only", "-q", "-p", "no:cacheprovider", *sys.argv[1:]],
                     plugins=[Groups()]))
'''


def _groups(*paths: str) -> dict[str, str]:
    proc = subprocess.run([sys.executable, "-c", PROBE, *paths], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rows = [ln.split(" ", 2) for ln in proc.stdout.splitlines() if ln.startswith("GROUP ")]
    return {nodeid: group for _, group, nodeid in rows}


def test_sandbox_tests_share_a_group_and_the_rest_is_ungrouped():
    groups = _groups("tests/grader/test_redteam_runtime.py", "tests/grader/test_gates.py",
                     "tests/release/test_gradescope.py", "tests/labs/test_registry.py",
                     "tests/test_background.py")
    assert groups, "nothing collected"
    for nodeid, group in groups.items():
        if nodeid.endswith("test_a_batch_with_a_hanging_job_finishes"):
            assert group == "waits-for-a-deadline", nodeid      # its own group, kept
        elif nodeid.startswith(("tests/grader/", "tests/release/test_gradescope.py")):
            assert group == "sandbox", nodeid
        else:
            assert group == "-", nodeid
    assert "waits-for-a-deadline" in groups.values()
