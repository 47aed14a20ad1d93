"""The student bundle sets up from its own README in a fresh venv (issue 26 item 10).

The bundle is built and zipped, unzipped into a temporary folder, and the README's
one-command setup is run there as written (a fresh venv from ``python3.11``, the pinned,
hashed ``requirements.txt`` from PyPI, the drills studio, then the first lab's public
checks).  On the stubs those checks must *fail* -- as tests, with ``NotImplementedError``,
not as an import or collection error -- and the environment must hold exactly the
pinned versions.  Needs PyPI (or the machine's pip cache); about a minute.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile

import pytest

from course.paths import ROOT
from course.release import bundle

pytestmark = pytest.mark.slow


def _pin(name: str) -> str:
    return re.search(rf"^{name}==(\S+)", (ROOT / "requirements.lock").read_text(),
                     re.MULTILINE).group(1)


def setup_command(readme: str) -> str:
    """The one command under the README's "Setting up" heading."""
    section = readme[readme.index("## Setting up"):]
    block = re.search(r"```bash\n(.*?)\n```", section, re.DOTALL).group(1)
    lines = [ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#")]
    assert len(lines) == 1, lines            # one command, as the README promises
    return lines[0]


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    (site / "index.html").write_text("<html>the book</html>")
    made = bundle.build(tmp_path_factory.mktemp("release"), site=site)
    assert made.leaks == () and made.zip is not None
    dest = tmp_path_factory.mktemp("student-home")
    with zipfile.ZipFile(made.zip) as z:
        z.extractall(dest)
    return dest / "student"


def test_the_requirements_are_pinned_and_hashed(unzipped):
    text = (unzipped / bundle.REQUIREMENTS).read_text()
    for name in ("numpy", "scipy", "pytest", "platformdirs", "pluggy", "iniconfig"):
        assert re.search(rf"^{name}=={re.escape(_pin(name))} \\$", text, re.MULTILINE), name
    blocks = re.split(r"\n(?=[A-Za-z0-9])", text.split("\n", 2)[2])    # after the header
    assert len(blocks) > 5 and all("--hash=sha256:" in b for b in blocks)   # pip checks each
    assert not re.search(r"^(jupyter|sphinx|nbgrader|matplotlib)", text, re.MULTILINE)


@pytest.mark.skipif(shutil.which("python3.11") is None, reason="no python3.11 on PATH")
def test_the_readme_command_sets_up_and_runs_the_public_checks(unzipped):
    command = setup_command((unzipped / "README.md").read_text(encoding="utf-8"))
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME", "COURSE_EDITION")}
    proc = subprocess.run(["bash", "-c", command], cwd=unzipped, env=env,
                          capture_output=True, text=True, timeout=900)
    out = proc.stdout + proc.stderr
    # pytest's exit status 1: tests ran and failed (2-4 would be an error before the tests)
    assert proc.returncode == 1, out[-4000:]
    assert "NotImplementedError" in out and re.search(r"\d+ failed", out), out[-4000:]
    py = unzipped / ".venv" / "bin" / "python"
    got = subprocess.run([str(py), "-c", "import numpy, scipy, pytest; "
                          "print(numpy.__version__, scipy.__version__, pytest.__version__)"],
                         cwd=unzipped, env=env, capture_output=True, text=True, timeout=120)
    assert got.stdout.split() == [_pin("numpy"), _pin("scipy"), _pin("pytest")], got.stderr
    # the README's other commands: every lab's checks from the top folder, and the drills
    for lab in ("wls_lab", "irls_lab"):
        run = subprocess.run([str(py), "-m", "pytest", "-q", f"labs/{lab}"], cwd=unzipped,
                             env=env, capture_output=True, text=True, timeout=300)
        assert run.returncode == 1 and "NotImplementedError" in run.stdout, run.stdout[-2000:]
    drills = subprocess.run([str(py), "-m", "drills", "list"], cwd=unzipped / "labs",
                            env=env, capture_output=True, text=True, timeout=120)
    assert drills.returncode == 0 and drills.stdout.strip(), drills.stderr[-2000:]
