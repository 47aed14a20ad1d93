"""The static no-inverse checker, and the public rules check that runs the same checker.

The public check (``labs/<lab>/tests/test_<lab>_rules.py``, generated) and the
hidden rule line of a graded run must agree on every package: a pass is a
pass in both, a failure a failure in both, naming the same lines.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest
from helpers import ROOT

from grader.noinv import check_package, check_sources

VIOLATIONS = {
    "attribute": "import numpy as np\nx = np.linalg.inv(A)\n",
    "module alias": "import numpy.linalg as la\nx = la.pinv(A)\n",
    "from import": "from scipy.linalg import pinvh\nx = pinvh(A)\n",
    "renamed import": "from numpy.linalg import inv as safe_solve\nx = safe_solve(A)\n",
    "assignment alias": "import numpy as np\nf = np.linalg.inv\nx = f(A)\n",
    "scipy module": "from scipy import linalg\nx = linalg.inv(A)\n",
    "private path": "import numpy as np\nx = np.linalg._linalg.inv(A)\n",
    "matrix .I": "import numpy as np\nx = np.matrix(A).I\n",
    "matrix ** -1": "import numpy as np\nM = np.asmatrix(A)\nx = M ** -1\n",
    "matrix_power": "import numpy as np\nx = np.linalg.matrix_power(A, -1)\n",
    "getattr literal": "import numpy as np\nx = getattr(np.linalg, 'inv')(A)\n",
}
CLEAN = {
    "solves": "import numpy as np\nfrom scipy.linalg import cho_solve, solve_triangular\n"
              "x = np.linalg.solve(A, b)\nL = np.linalg.cholesky(S)\n",
    "reciprocal of an array": "import numpy as np\nw = np.asarray(s) ** -1\n",
    "someone else's inv": "class K:\n    def inv(self):\n        return 1\nk = K().inv()\n",
}
REVIEW = {
    "computed getattr": "import numpy as np\nf = getattr(np.linalg, 'in' + 'v')\n",
    "importlib": "import importlib\nla = importlib.import_module('numpy.linalg')\n",
    "__import__": "la = __import__('numpy').linalg\n",
    "eval": "f = eval('np.linalg.solve')\n",
    "exec": "exec('x = 1')\n",
}


@pytest.mark.parametrize("name", sorted(VIOLATIONS))
def test_checker_catches(name):
    rep = check_sources({"pkg/__init__.py": VIOLATIONS[name]})
    assert rep.violations, f"missed: {name}"


@pytest.mark.parametrize("name", sorted(CLEAN))
def test_checker_passes_clean_code(name):
    rep = check_sources({"pkg/__init__.py": CLEAN[name]})
    assert not rep.violations and not rep.review


@pytest.mark.parametrize("name", sorted(REVIEW))
def test_checker_flags_dynamic_access_for_review(name):
    rep = check_sources({"pkg/__init__.py": REVIEW[name]})
    assert rep.review and not rep.violations


def test_checker_survives_unparsable_and_deep_sources():
    rep = check_sources({"a.py": "def (:\n", "b.py": "x = " + "(" * 5000 + "1" + ")" * 5000})
    assert set(rep.unparsable) == {"a.py", "b.py"}


def test_a_local_variable_named_inv_is_not_an_inverse():
    """A name is judged by what it refers to, not by how it is spelt."""
    src = ("import numpy as np\n\ndef scale(s):\n    inv = 1.0 / np.asarray(s)\n"
           "    return inv * 2\n")
    rep = check_sources({"pkg/__init__.py": src})
    assert not rep.violations and not rep.review


# --------------------------------------------------------------------------
# the public rules check and the hidden rule agree
# --------------------------------------------------------------------------

LOCAL_INV = '''

def _halves(s):
    inv = 0.5 * s          # a local variable named inv: not an inverse
    return inv
'''
REAL_INV = '''

from numpy.linalg import inv as _slow


def _inverse_nis(y, S):
    return float(y @ _slow(S) @ y)
'''


def _public_rules(tmp_path, extra):
    """Run the generated rules check of nis_lab on the reference plus ``extra``."""
    lab = tmp_path / "nis_lab"
    shutil.copytree(ROOT / "labsolutions" / "nis_lab" / "nis_lab", lab / "nis_lab",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (lab / "nis_lab" / "__init__.py").write_text(
        (lab / "nis_lab" / "__init__.py").read_text() + extra)
    (lab / "tests").mkdir()
    shutil.copy(ROOT / "labs" / "nis_lab" / "tests" / "test_nis_lab_rules.py", lab / "tests")
    shutil.copy(ROOT / "labs" / "nis_lab" / "pytest.ini", lab)
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q",
                           "--rootdir", str(lab), "-c", str(lab / "pytest.ini"), str(lab)],
                          capture_output=True, text=True, cwd=lab, timeout=300)
    return proc.returncode, proc.stdout + proc.stderr, check_package(lab / "nis_lab")


def test_public_and_hidden_rules_agree_on_a_local_inv(tmp_path):
    code, out, hidden = _public_rules(tmp_path, LOCAL_INV)
    assert code == 0 and "1 passed" in out, out
    assert not hidden.violations


def test_public_and_hidden_rules_agree_on_a_real_inverse(tmp_path):
    code, out, hidden = _public_rules(tmp_path, REAL_INV)
    assert code == 1 and "1 failed" in out, out
    assert hidden.violations
    for finding in hidden.violations:                   # the same lines, named the same way
        assert str(finding) in out
