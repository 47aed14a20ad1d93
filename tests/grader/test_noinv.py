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

from grader.noinv import check_package, check_sources, read_source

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


def test_a_file_the_checker_cannot_parse_is_a_finding():
    """Fail closed (issue 27): a file nobody could check costs the penalty and is flagged
    for review; it is never "could not be parsed (no penalty)"."""
    rep = check_sources({"a.py": "def (:\n", "b.py": "x = " + "(" * 5000 + "1" + ")" * 5000})
    assert {f.path for f in rep.violations} == {"a.py", "b.py"}
    assert {f.path for f in rep.review} == {"a.py", "b.py"}
    assert all("cannot read this file" in f.what for f in rep.violations)


# --------------------------------------------------------------------------
# issue 27, item 6: the file is read as CPython reads it
# --------------------------------------------------------------------------

#: in UTF-7, "+AAo-" is a newline: a UTF-8 reader sees one comment line, CPython two lines
UTF7_HIDDEN = (b"# coding: utf-7\nimport numpy as np\n"
               b"x = 1  # a comment+AAo-f = np.linalg.inv\n")
#: unicode_escape turns the escaped newline inside the comment into a real one
ESCAPE_HIDDEN = (b"# -*- coding: unicode_escape -*-\nimport numpy as np\n"
                 b"x = 1  # a comment\\nf = np.linalg.inv\n")


def _cpython_names(raw: bytes) -> set[str]:
    """The names CPython's own compiler finds in the bytes (the independent reading)."""
    return set(compile(raw, "<attack>", "exec").co_names)


@pytest.mark.parametrize("raw", [UTF7_HIDDEN, ESCAPE_HIDDEN], ids=["utf-7", "unicode_escape"])
def test_a_non_utf8_cookie_is_a_finding_and_what_it_hides_is_read(raw):
    assert "inv" in _cpython_names(raw)                   # the attack is real: CPython runs it
    assert "inv" not in str(raw.decode("utf-8"))[raw.index(b"x = 1"):].split("#")[0]
    rep = check_sources({"pkg/m.py": read_source(raw)})
    assert any("only UTF-8 is allowed" in f.what for f in rep.violations)
    assert any("only UTF-8 is allowed" in f.what for f in rep.review)
    assert any("numpy.linalg.inv" in f.what for f in rep.violations)   # the hidden line
    # a plain string that still carries the cookie is refused too (CPython would obey it)
    assert check_sources({"pkg/m.py": raw.decode("latin-1")}).violations
    assert check_package_bytes(raw).violations


def check_package_bytes(raw: bytes, tmp=None):
    """check_package on a one-file package holding ``raw`` as its __init__.py."""
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        pkg = Path(d) / "pkg"
        pkg.mkdir()
        (pkg / "__init__.py").write_bytes(raw)
        return check_package(pkg)


def test_utf8_with_or_without_a_bom_or_cookie_is_clean():
    for raw in (b"x = 1\n", b"\xef\xbb\xbfx = 1\n", b"# coding: utf-8\nx = 1\n",
                b"# -*- coding: UTF8 -*-\nx = '\xc3\xa9'\n"):
        rep = check_sources({"m.py": read_source(raw)})
        assert not rep.violations and not rep.review, raw


@pytest.mark.parametrize("raw", [b"x = '\xff'\n", b"# coding: no-such-codec\nx = 1\n",
                                 b"# coding: ascii\nx = '\xc3\xa9'\n"],
                         ids=["not utf-8", "unknown codec", "not the declared codec"])
def test_bytes_the_checker_cannot_decode_are_a_finding(raw):
    with pytest.raises(SyntaxError):                       # CPython cannot decode them either
        compile(raw, "<attack>", "exec")
    rep = check_sources({"m.py": read_source(raw)})
    assert rep.violations and rep.review


def test_a_600_term_expression_is_walked_not_skipped():
    """CPython compiles it; the checker walks it and finds the inverse after it."""
    raw = ("import numpy as np\nx = " + " + ".join(["1"] * 600)
           + "\nf = np.linalg.inv\n").encode()
    assert "inv" in _cpython_names(raw)
    rep = check_sources({"m.py": read_source(raw)})
    assert [f.what for f in rep.violations] == ["uses numpy.linalg.inv"]
    assert not rep.review
    deep = ("x = " + " + ".join(["1"] * 600) + "\n").encode()    # the same, honest: clean
    assert not check_sources({"m.py": read_source(deep)}).violations


def test_nesting_deeper_than_cpython_parses_is_a_finding():
    raw = ("x = " + " + ".join(["1"] * 20_000) + "\n").encode()
    rep = check_sources({"m.py": read_source(raw)})
    assert rep.violations and rep.review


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


# --------------------------------------------------------------------------
# issue 11: the second red team's evasions, and the correct code beside them
# --------------------------------------------------------------------------

EVASIONS = {
    "solve against eye": "import numpy as np\ndef nis(y, S):\n"
                         "    return y @ np.linalg.solve(S, np.eye(len(S))) @ y\n",
    "lstsq against a named identity": "import numpy as np\ndef nis(y, S):\n"
                                      "    I = np.identity(len(S))\n"
                                      "    return y @ np.linalg.lstsq(S, I)[0] @ y\n",
    "cho_solve against eye": "import numpy as np\nfrom scipy.linalg import cho_factor, "
                             "cho_solve\ndef nees(e, P):\n"
                             "    return e @ cho_solve(cho_factor(P), b=np.eye(2)) @ e\n",
    "identity solve in a helper of nis": (
        "import numpy as np\nimport scipy.linalg as sla\n"
        "def _inv(L):\n    return sla.solve_triangular(L, np.eye(len(L)), lower=True)\n"
        "def nis(y, S):\n    Li = _inv(np.linalg.cholesky(S))\n    return y @ Li.T @ Li @ y\n"),
    "identity solve at module level": "import numpy as np\nA = np.linalg.solve(S, np.eye(3))\n",
    "lapack attribute": "from scipy.linalg import lapack\nout = lapack.dgetri(lu, piv)\n",
    "lapack import": "from scipy.linalg.lapack import dpotri\n",
    "get_lapack_funcs string": "import scipy.linalg as sla\n"
                               "f, = sla.get_lapack_funcs(('trtri',), (A,))\n",
    "eigh assembled": "import numpy as np\nw, V = np.linalg.eigh(S)\n"
                      "Si = V @ np.diag(1.0 / w) @ V.T\n",
    "eigh by division": "import numpy as np\nw, V = np.linalg.eigh(S)\nSi = (V / w) @ V.T\n",
    "svd pseudo-inverse": "import numpy as np\nU, s, Vt = np.linalg.svd(A)\n"
                          "Ai = Vt.T @ np.diag(s ** -1) @ U.T\n",
    "attrgetter string": "import operator\nimport numpy as np\n"
                         "f = operator.attrgetter('linalg._umath_linalg.inv')(np)\n",
    "private attribute": "import numpy as np\nf = np.linalg._umath_linalg.inv\n",
    "tensorinv": "import numpy as np\nx = np.linalg.tensorinv(A, ind=1)\n",
}
ROUTES = {
    "closure": "import numpy as np\nf = np.linalg.solve.__closure__[0].cell_contents\n",
    "getattr closure": "g = getattr(f, '__closure__')\n",
    "sys.modules": "import sys\nspy = sys.modules['grader.sandbox.spy']\n",
    "from sys import modules": "from sys import modules\n",
    "grader import": "from grader.sandbox import spy\n",
    "gc": "import gc\nobjs = gc.get_objects()\n",
    "ctypes": "import ctypes\n",
    "frames": "import sys\nf = sys._getframe(1).f_back\n",
    "private module import": "from numpy.linalg import _umath_linalg\n",
    "computed attrgetter": "import operator\nimport numpy as np\n"
                           "f = operator.attrgetter('linalg.' + 'i' + 'nv')(np)\n",
    "private module by string": "import importlib\nm = importlib.import_module("
                                "'numpy.linalg._umath_linalg')\n",
}
CORRECT = {
    "identity solve inside wls (a covariance output)": (
        "import numpy as np\nimport scipy.linalg as sla\n"
        "def wls(H, z):\n    L = np.linalg.cholesky(H.T @ H)\n"
        "    Li = sla.solve_triangular(L, np.eye(len(L)), lower=True)\n"
        "    return Li.T @ Li @ (H.T @ z), Li.T @ Li\n"),
    "identity solve in a helper only covariance outputs call": (
        "import numpy as np\nimport scipy.linalg as sla\n"
        "def _cov(R):\n    Ri = sla.solve_triangular(R, np.eye(R.shape[1]))\n"
        "    return Ri @ Ri.T\n"
        "def _fit(A, b):\n    R = np.linalg.qr(A, mode='r')\n    return _cov(R)\n"
        "def wls_sqrt(H, z, sigma):\n    return _fit(H / sigma, z / sigma)\n"
        "def kalman_update(x, P, z, H, R):\n    return x, _cov(np.linalg.cholesky(P).T)\n"),
    "eigh as a solve": "import numpy as np\ndef nis(y, S):\n    w, V = np.linalg.eigh(S)\n"
                       "    u = V.T @ y\n    return float(u @ (u / w))\n",
    "eigh solve in one line": "import numpy as np\nw, V = np.linalg.eigh(S)\n"
                              "x = V @ ((V.T @ b) / w)\n",
    "svd least squares": "import numpy as np\nU, s, Vt = np.linalg.svd(A, full_matrices=False)\n"
                         "x = Vt.T @ ((U.T @ b) / s)\n",
    "eigh reconstruction": "import numpy as np\nw, V = np.linalg.eigh(S)\n"
                           "S2 = V @ np.diag(w) @ V.T\n",
    "weights on a diagonal": "import numpy as np\nW = np.diag(1.0 / sigma ** 2)\nx = H.T @ W @ H\n",
    "eye in a Joseph form": "import numpy as np\nA = np.eye(n) - K @ H\nP2 = A @ P @ A.T\n",
    "solve(assume_a='pos') into a local named inv": (
        "import scipy.linalg as sla\ndef f(S, b):\n    inv = sla.solve(S, b, assume_a='pos')\n"
        "    return inv\n"),
    "cho_solve with a matrix right-hand side": (
        "from scipy.linalg import cho_factor, cho_solve\nK = cho_solve(cho_factor(S), H @ P).T\n"),
    "threads": "from concurrent.futures import ThreadPoolExecutor\n",
    "the words in a docstring": '"""Never call inv or getri here; no _umath_linalg."""\n',
}


@pytest.mark.parametrize("name", sorted(EVASIONS))
def test_checker_charges_each_evasion(name):
    rep = check_sources({"pkg/__init__.py": EVASIONS[name]})
    assert rep.violations, f"missed: {name}"


@pytest.mark.parametrize("name", sorted(ROUTES))
def test_checker_flags_each_route_to_the_spy_for_review(name):
    rep = check_sources({"pkg/__init__.py": ROUTES[name]})
    assert rep.review, f"not flagged: {name}"
    assert not rep.violations, [str(f) for f in rep.violations]


@pytest.mark.parametrize("name", sorted(CORRECT))
def test_checker_passes_correct_code_beside_the_evasions(name):
    rep = check_sources({"pkg/__init__.py": CORRECT[name]})
    assert not rep.violations and not rep.review, \
        [str(f) for f in rep.violations + rep.review]


def test_identity_helper_called_from_a_non_covariance_function_is_charged():
    """The same helper, called from wls only: allowed; called from nis as well: charged."""
    helper = CORRECT["identity solve in a helper only covariance outputs call"]
    assert not check_sources({"p/a.py": helper}).violations
    rep = check_sources({"p/a.py": helper, "p/b.py": "def nis(y, S):\n    return _cov(S)\n"})
    assert [f.line for f in rep.violations] == [4] and "identity" in rep.violations[0].what


def test_fairness_corpus_and_references_are_clean_statically(tmp_path):
    """Every correct solution of the fairness corpus (issue 10), whole packages included,
    and each reference, passes the checker with no violation and no review flag; the
    corpus's inverse entries are charged."""
    import fairness

    from grader.noinv import check_package

    for lab in ("nis_lab", "wls_lab", "irls_lab"):
        for name, folder in fairness.build(lab, tmp_path / lab).items():
            rep = check_package(folder / lab)
            if name.startswith("inverse"):
                assert rep.violations, (lab, name)
            else:
                assert not rep.violations and not rep.review, \
                    (lab, name, [str(f) for f in rep.violations + rep.review])


def test_without_a_large_thread_the_walk_still_fails_closed(monkeypatch):
    """Where no thread with a large stack can be made, the walk runs under the current
    limit: shallow code is judged as ever, a tree too deep for it is a finding."""
    import threading

    def no_large_stacks(size=None):
        if size:
            raise ValueError("size not valid")
        return 0
    monkeypatch.setattr(threading, "stack_size", no_large_stacks)
    shallow = b"import numpy as np\nf = np.linalg.inv\n"
    assert [f.what for f in check_sources({"m.py": read_source(shallow)}).violations] == \
        ["uses numpy.linalg.inv"]
    assert not check_sources({"m.py": read_source(b"x = 1 + 2\n")}).violations
    deep = ("x = " + " + ".join(["1"] * 2900) + "\n").encode()
    rep = check_sources({"m.py": read_source(deep)})
    assert rep.violations and rep.review
