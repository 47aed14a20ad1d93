"""End to end: results.json schema, feedback hygiene, zips, the CLI, the no-inverse line,
dependency gating, per-student seeds, and that the hidden suites can fail.

The submissions of one lab are graded together, once, as a batch (parallel
jobs, each submission in its own sandbox), and the tests inspect what that
run wrote; a test that needs other options grades on its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from helpers import FAST, PARTLY_WRONG, REF_NIS, ROOT, grade_set, make_submission

from course.labs import VISIBILITIES
from course.labs import lab as lab_record
from grader.harness import rng_for, student_seed
from grader.limits import Limits
from grader.pipeline import Options, grade

INV_NIS = '''
import numpy as np


def nis(y, S):
    y = np.atleast_1d(np.asarray(y, float)); S = np.atleast_2d(S)
    return float(y @ np.linalg.solve(S, y))
'''
WINDOW_SUMS = '''
import numpy as np


def rolling_nis(Y, S, N=50, alpha=0.05):
    Y = np.asarray(Y, float); v = nis(Y, S)
    w = np.lib.stride_tricks.sliding_window_view(v, N)
    mean = w.sum(axis=1) / N
    lo, hi = nis_band(N, Y.shape[1], alpha)
    return RollingNIS(np.arange(N, len(v) + 1), mean, (mean >= lo) & (mean <= hi))


def gate_batch(Y, S, p=0.95):
    from scipy.stats import chi2
    Y = np.asarray(Y, float)
    d2 = np.diag(Y @ np.linalg.solve(np.asarray(S, float), Y.T)).copy()
    return d2, d2 < chi2.ppf(p, Y.shape[1])
'''
EXPLICIT_INV = "\nimport numpy as np\nfrom numpy.linalg import inv\n_unused = inv(np.eye(2))\n"
DYNAMIC_INV = '''
import numpy as np

_f = getattr(np.linalg, 'in' + 'v')


def wls(H, z, R=None, x0=None, P0=None):
    H = np.atleast_2d(np.asarray(H, float)); z = np.asarray(z, float)
    P = _f(H.T @ H)
    return P @ H.T @ z, P
'''
NORMAL_EQUATIONS = '''
import numpy as np


def wls_sqrt(H, z, sigma, x0=None, sigma0=None):
    H = np.asarray(H, float); z = np.asarray(z, float)
    s = np.asarray(sigma, float)
    A = H / s.reshape(-1, 1) if np.ndim(sigma) else H / sigma
    b = z / sigma
    P = np.linalg.solve(A.T @ A, np.eye(A.shape[1]))
    return P @ (A.T @ b), P
'''


def _zip(path, entries):
    """A zip of ``{name: text or a file to copy}``; a name ending in '@link' is a symlink."""
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries.items():
            if name.endswith("@link"):
                info = zipfile.ZipInfo(name.removesuffix("@link"))
                info.external_attr = 0o120777 << 16
                zf.writestr(info, str(data))
            elif hasattr(data, "read_text"):
                zf.write(data, name)
            else:
                zf.writestr(name, data)
    return path


@pytest.fixture(scope="module")
def nis_run(sandbox, tmp_path_factory):
    """Every nis_lab submission of this file, graded in one batch."""
    root = tmp_path_factory.mktemp("nis-run")
    subs = root / "subs"
    subs.mkdir()
    given = {
        "partly": make_submission(subs / "partly", base="ref", appended=PARTLY_WRONG),
        "noisy": make_submission(subs / "noisy", base="stub",
                                 appended="\nprint('x' * 500_000)\n"),
        "inv_nis": make_submission(subs / "inv_nis", base="ref", appended=INV_NIS),
        "bob": _zip(subs / "bob.zip", {"my-submission/nis_lab/__init__.py": REF_NIS,
                                        "my-submission/notes.txt": "hello"}),
        "link": _zip(subs / "link.zip", {"nis_lab/__init__.py@link": REF_NIS}),
        "junk": subs / "junk.txt",
    }
    given["junk"].write_text("nothing")
    for i, entry in enumerate(["/etc/evil.py", "a/../../evil.py", "C:/evil.py"]):
        given[f"slip{i}"] = _zip(subs / f"slip{i}.zip", {"nis_lab/__init__.py": REF_NIS,
                                                          entry: "x = 1\n"})
    return grade_set(given, root / "out", limits=Limits())     # production limits


@pytest.fixture(scope="module")
def wls_run(sandbox, tmp_path_factory):
    root = tmp_path_factory.mktemp("wls-run")
    subs = root / "subs"
    given = {name: make_submission(subs / name, "wls_lab", "ref", extra) for name, extra in (
        ("honest", ""), ("cheat", EXPLICIT_INV), ("sneaky", DYNAMIC_INV),
        ("naive", NORMAL_EQUATIONS))}
    return grade_set(given, root / "out", lab="wls_lab", limits=Limits())


# --------------------------------------------------------------------------
# results.json and feedback.md
# --------------------------------------------------------------------------

def test_results_json_schema(nis_run):
    res = nis_run["partly"].results
    for key, typ in (("score", float), ("max_score", float), ("execution_time", float),
                     ("output", str), ("tests", list)):
        assert isinstance(res[key], typ), key
    numbers = set()
    for t in res["tests"]:
        assert {"name", "number", "score", "max_score", "status", "output", "visibility"} <= set(t)
        assert isinstance(t["score"], float) and isinstance(t["max_score"], float)
        assert t["status"] in ("passed", "failed") and t["visibility"] in VISIBILITIES
        assert t["number"] not in numbers
        numbers.add(t["number"])
        if "public" in t["tags"]:
            assert t["visibility"] == "visible"
        if "hidden" in t["tags"]:
            assert t["visibility"] == "after_due_date"
        if t["max_score"] > 0:
            assert 0 <= t["score"] <= t["max_score"]
            assert (t["status"] == "passed") == (t["score"] == t["max_score"])
    assert res["max_score"] == pytest.approx(sum(t["max_score"] for t in res["tests"]))
    assert res["score"] == pytest.approx(max(0.0, sum(t["score"] for t in res["tests"])))
    assert 0 < res["score"] < res["max_score"]          # partly wrong: some, not all
    assert nis_run["partly"].row.score == res["score"]


def test_the_rules_line_replaces_the_public_rules_check(nis_run):
    """One rules line (3.1); the public no-inverse check is not run a second time for points."""
    tests = nis_run["partly"].results["tests"]
    assert [t["number"] for t in tests if "rule" in t["tags"]] == ["3.1"]
    public = [t["name"] for t in tests if "public" in t["tags"]]
    assert public and not any("inverse" in name for name in public)


def test_hidden_failures_show_only_fixed_messages(nis_run):
    """No expected value, no assert text, no traceback, no suite source in a hidden failure."""
    run = nis_run["partly"]
    hidden_failed = [t for t in run.results["tests"]
                     if "hidden" in t["tags"] and t["status"] == "failed"]
    assert hidden_failed
    import nis_lab as ref
    secrets = [repr(ref.nis(0.40, 0.02 ** 2)), "400.0", "Traceback", "assert ", "expect_",
               "E   ", "credit.part", "ref."]
    for t in hidden_failed:
        for s in secrets:
            assert s not in t["output"], (t["name"], s)
    two_cm = next(t for t in hidden_failed if "2 cm claim" in t["name"] and "nis()" in t["name"])
    assert two_cm["output"].startswith("nis() on the 2 cm claim")
    hidden_part = run.feedback.split("## Hidden tests")[1].split("## Rules")[0]
    assert "Score:" in run.feedback and "400.0" not in hidden_part
    assert "Traceback" not in hidden_part


def test_student_output_is_truncated(nis_run):
    res = nis_run["noisy"].results
    assert "truncated" in res["output"] and len(res["output"]) < 40_000
    assert len(nis_run["noisy"].feedback) < 60_000


@pytest.fixture(scope="module")
def hidden_visibility_run(sandbox, tmp_path_factory):
    """The stub graded in this process with hidden tests hidden, PYTEST_ADDOPTS set to
    something that would break pytest: (results, environment before, environment after)."""
    root = tmp_path_factory.mktemp("visibility")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PYTEST_ADDOPTS", "--no-such-option -x")
        before = dict(os.environ)
        res = grade("nis_lab", make_submission(root / "s", base="stub"), root / "out",
                    Options(student_id="alice", limits=FAST, hidden_visibility="hidden"))
        after = dict(os.environ)
    return res, (root / "out" / "feedback.md").read_text(), before, after


def test_visibility_is_configurable(hidden_visibility_run):
    res, feedback, _, _ = hidden_visibility_run
    assert {t["visibility"] for t in res.tests if "hidden" in t["tags"]} == {"hidden"}
    assert {t["visibility"] for t in res.tests if "public" in t["tags"]} == {"visible"}
    assert "## Hidden tests" not in feedback             # hidden means not in the student's copy
    assert res.score == 0 and not res.grader_errors


def test_grading_leaves_the_environment_as_it_was(hidden_visibility_run):
    """pytest never saw PYTEST_ADDOPTS (the run completed), and it is back afterwards."""
    res, _, before, after = hidden_visibility_run
    assert after == before and after["PYTEST_ADDOPTS"] == "--no-such-option -x"
    assert len(res.tests) > 40


# --------------------------------------------------------------------------
# zips and the command line
# --------------------------------------------------------------------------

def test_zip_of_the_package_folder(nis_run):
    res = nis_run["bob"].results
    assert res["score"] == res["max_score"] > 0
    assert res["extra_data"]["student_id"] == "bob"


@pytest.mark.parametrize("i", range(3))
def test_zip_escapes_are_refused(nis_run, i):
    res = nis_run[f"slip{i}"].results
    assert res["score"] == 0 and "escapes" in res["output"]


def test_zip_symlink_entries_are_not_followed(nis_run):
    assert nis_run["link"].results["score"] == 0


def test_not_a_submission(nis_run):
    res = nis_run["junk"].results
    assert res["score"] == 0 and "could not be graded" in res["output"]


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "grader", *args], capture_output=True,
                          text=True, cwd=ROOT, env=env, timeout=300)


def test_cli_grade_exit_codes(sandbox, tmp_path):
    r = _cli("grade", "--lab", "nis_lab", "--submission", str(ROOT / "labs" / "nis_lab"),
             "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "out" / "results.json").read_text())
    assert res["score"] == 0 and (tmp_path / "out" / "feedback.md").exists()
    assert _cli("grade", "--lab", "no_such_lab", "--submission", ".", "--out",
                str(tmp_path / "x")).returncode == 2


def test_refuses_without_a_sandbox_unless_told(tmp_path):
    """With no bubblewrap on PATH: refuse (exit 2); --unsafe-no-sandbox grades and says so."""
    env = {k: v for k, v in os.environ.items() if k != "PATH"}
    env["PATH"] = str(tmp_path / "empty-bin")
    args = ["grade", "--lab", "nis_lab", "--submission", str(ROOT / "labsolutions" / "nis_lab")]
    r = _cli(*args, "--out", str(tmp_path / "a"), env=env)
    assert r.returncode == 2 and "sandbox" in r.stderr
    assert not (tmp_path / "a" / "results.json").exists()
    r = _cli(*args, "--out", str(tmp_path / "b"), "--unsafe-no-sandbox", env=env)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "b" / "results.json").read_text())
    assert "WITHOUT a sandbox" in res["output"] and res["extra_data"]["sandboxed"] is False
    assert res["score"] == res["max_score"] > 0


# --------------------------------------------------------------------------
# the no-inverse line
# --------------------------------------------------------------------------

def test_inverse_costs_the_penalty_once(wls_run):
    """An explicit inverse costs the registry's fraction of the lab's points, on the rules
    line, once: every other line scores as the honest twin's."""
    honest, cheat = wls_run["honest"].results, wls_run["cheat"].results
    line = next(t for t in cheat["tests"] if "no-inv" in t["tags"])
    penalty = lab_record("wls_lab").inverse_penalty * honest["max_score"]
    assert line["status"] == "failed" and line["score"] == pytest.approx(-penalty)
    assert "__init__.py" in line["output"] and f"costs {penalty:g} points" in line["output"]
    assert cheat["score"] == pytest.approx(honest["score"] - penalty)
    assert [t["score"] for t in cheat["tests"] if "rule" not in t["tags"]] == \
        [t["score"] for t in honest["tests"] if "rule" not in t["tags"]]


def test_dynamic_inverse_is_flagged_and_seen_by_the_spy(wls_run):
    line = next(t for t in wls_run["sneaky"].results["tests"] if "no-inv" in t["tags"])
    assert "review" in line["tags"] and "dynamic access" in line["output"]
    assert "worker saw" in line["output"] and line["status"] == "failed"


# --------------------------------------------------------------------------
# the suites: they can fail, gate dependencies, and seed per student
# --------------------------------------------------------------------------

def test_normal_equations_fail_the_conditioning_test(wls_run):
    """An inverse of H^T H in wls_sqrt loses the digits QR keeps, and the suite notices."""
    naive = wls_run["naive"]
    assert naive.line("condition number 1e8")["status"] == "failed"
    assert naive.line("the three rangefinders, every sensor")["status"] == "passed"


def test_an_inverse_based_nis_fails_the_non_pd_test(nis_run):
    t = nis_run["inv_nis"].line("raise LinAlgError on an indefinite S")
    assert t["status"] == "failed"
    assert "nis(): an indefinite S must raise LinAlgError" in t["output"]
    assert "returned instead of raising LinAlgError" in t["output"]


def test_complexity_tests_catch_window_sums_and_k_by_k_gates(sandbox, tmp_path):
    run = grade_set({"slow": make_submission(tmp_path / "slow", appended=WINDOW_SUMS)},
                    tmp_path / "out", jobs=1, limits=Limits(call_seconds=20,
                                                            budget_seconds=120))["slow"]
    assert run.line("K and N both 128x larger")["status"] == "failed"
    assert run.line("gate_batch() scales linearly")["status"] == "failed"
    assert run.line("16x the updates")["status"] == "passed"


def test_gating_charges_a_bug_once(nis_run):
    """A wrong nis() fails the nis tests but not rolling_nis's gated random test."""
    assert nis_run["partly"].line("random (K, m) batches")["status"] == "failed"
    assert nis_run["partly"].line("rolling_nis() on a random log")["status"] == "passed"


def test_seeds_differ_per_student():
    a, b = student_seed("nis_lab", "alice"), student_seed("nis_lab", "bob")
    assert a != b and a == student_seed("nis_lab", "alice")
    x = rng_for(a, "test_nis_random_shared").standard_normal(5)
    y = rng_for(b, "test_nis_random_shared").standard_normal(5)
    assert not np.allclose(x, y)
