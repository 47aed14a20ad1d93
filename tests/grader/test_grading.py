"""End to end: results.json schema, feedback hygiene, zips, the CLI, the no-inv
line, dependency gating, per-student seeds, and that the hidden suites can fail."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from helpers import FAST, PARTLY_WRONG, REF_NIS, ROOT, write_submission
from grader.harness import rng_for, student_seed
from grader.runner import Options, grade

REF_WLS = ROOT / "labsolutions" / "wls_lab" / "wls_lab" / "__init__.py"
VIS = {"hidden", "after_due_date", "after_published", "visible"}


def _grade(lab, sub, out, **kw):
    kw.setdefault("limits", FAST)
    return grade(lab, sub, out, Options(student_id=kw.pop("student", "alice"), **kw))


def _appended(path, code):
    return path.read_text() + "\n\n" + code


# --------------------------------------------------------------------------
# results.json and feedback.md
# --------------------------------------------------------------------------

def test_results_json_schema(sandbox, partly_source, tmp_path):
    res = _grade("nis_lab", write_submission(tmp_path / "s", partly_source), tmp_path / "out")
    on_disk = json.loads((tmp_path / "out" / "results.json").read_text())
    assert on_disk == res
    for key, typ in (("score", float), ("max_score", float), ("execution_time", float),
                     ("output", str), ("tests", list)):
        assert isinstance(res[key], typ), key
    numbers = set()
    for t in res["tests"]:
        assert {"name", "number", "score", "max_score", "status", "output", "visibility"} <= set(t)
        assert isinstance(t["score"], float) and isinstance(t["max_score"], float)
        assert t["status"] in ("passed", "failed") and t["visibility"] in VIS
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
    assert sum("rule" in t["tags"] for t in res["tests"]) == 1


def test_visibility_is_configurable(sandbox, stub_source, tmp_path):
    res = _grade("nis_lab", write_submission(tmp_path / "s", stub_source), tmp_path / "out",
                 hidden_visibility="hidden")
    assert {t["visibility"] for t in res["tests"] if "hidden" in t["tags"]} == {"hidden"}
    assert {t["visibility"] for t in res["tests"] if "public" in t["tags"]} == {"visible"}
    fb = (tmp_path / "out" / "feedback.md").read_text()
    assert "## Hidden tests" not in fb                  # hidden means not in the student's copy


def test_hidden_failures_show_only_fixed_messages(sandbox, partly_source, tmp_path):
    """No expected value, no assert text, no traceback, no suite source in a hidden failure."""
    res = _grade("nis_lab", write_submission(tmp_path / "s", partly_source), tmp_path / "out")
    hidden_failed = [t for t in res["tests"] if "hidden" in t["tags"] and t["status"] == "failed"]
    assert hidden_failed
    import nis_lab as ref
    secrets = [repr(ref.nis(0.40, 0.02 ** 2)), "400.0", "Traceback", "assert ", "expect_",
               "E   ", "credit.part", "ref."]
    for t in hidden_failed:
        for s in secrets:
            assert s not in t["output"], (t["name"], s)
    two_cm = next(t for t in hidden_failed if "2 cm claim" in t["name"] and "nis()" in t["name"])
    assert two_cm["output"].startswith("nis() on the 2 cm claim")
    fb = (tmp_path / "out" / "feedback.md").read_text()
    hidden_part = fb.split("## Hidden tests")[1].split("## Rules")[0]
    assert "Score:" in fb and "400.0" not in hidden_part and "Traceback" not in hidden_part


def test_student_output_is_truncated(sandbox, stub_source, tmp_path):
    noisy = stub_source + "\nprint('x' * 500_000)\n"
    res = _grade("nis_lab", write_submission(tmp_path / "s", noisy), tmp_path / "out")
    assert "truncated" in res["output"] and len(res["output"]) < 40_000
    assert len((tmp_path / "out" / "feedback.md").read_text()) < 60_000


# --------------------------------------------------------------------------
# zips and the command line
# --------------------------------------------------------------------------

def test_zip_of_the_package_folder(sandbox, tmp_path):
    z = tmp_path / "bob.zip"
    with zipfile.ZipFile(z, "w") as zf:               # wrapped in a top folder, as people zip
        zf.write(REF_NIS, "my-submission/nis_lab/__init__.py")
        zf.writestr("my-submission/notes.txt", "hello")
    res = grade("nis_lab", z, tmp_path / "out", Options(limits=FAST))
    assert res["score"] == res["max_score"] > 0
    assert res["extra_data"]["student_id"] == "bob"


@pytest.mark.parametrize("entry", ["/etc/evil.py", "a/../../evil.py", "C:/evil.py"])
def test_zip_escapes_are_refused(sandbox, tmp_path, entry):
    z = tmp_path / "slip.zip"
    with zipfile.ZipFile(z, "w") as zf:
        zf.write(REF_NIS, "nis_lab/__init__.py")
        zf.writestr(entry, "x = 1\n")
    res = grade("nis_lab", z, tmp_path / "out", Options(limits=FAST))
    assert res["score"] == 0 and "escapes" in res["output"]


def test_zip_symlink_entries_are_not_followed(sandbox, tmp_path):
    z = tmp_path / "link.zip"
    with zipfile.ZipFile(z, "w") as zf:
        info = zipfile.ZipInfo("nis_lab/__init__.py")
        info.external_attr = (0o120777 << 16)
        zf.writestr(info, str(REF_NIS))
    res = grade("nis_lab", z, tmp_path / "out", Options(limits=FAST))
    assert res["score"] == 0


def test_not_a_submission(sandbox, tmp_path):
    (tmp_path / "junk.txt").write_text("nothing")
    res = grade("nis_lab", tmp_path / "junk.txt", tmp_path / "out", Options(limits=FAST))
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
    r = _cli(*args, "--out", str(tmp_path / "b"), "--unsafe-no-sandbox", env=env)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "b" / "results.json").read_text())
    assert "WITHOUT a sandbox" in res["output"] and res["extra_data"]["sandboxed"] is False


# --------------------------------------------------------------------------
# the no-inverse line
# --------------------------------------------------------------------------

def test_inverse_costs_the_penalty(sandbox, tmp_path):
    honest = _grade("wls_lab", write_submission(tmp_path / "a", REF_WLS.read_text(), "wls_lab"),
                    tmp_path / "oa")
    cheat = _appended(REF_WLS, "from numpy.linalg import inv\n_unused = inv(np.eye(2))\n")
    res = _grade("wls_lab", write_submission(tmp_path / "b", cheat, "wls_lab"), tmp_path / "ob")
    line = next(t for t in res["tests"] if "no-inv" in t["tags"])
    assert line["status"] == "failed" and line["score"] == -10.0
    assert "__init__.py" in line["output"]
    assert res["score"] == pytest.approx(honest["score"] - 10.0)


def test_dynamic_inverse_is_flagged_and_seen_by_the_spy(sandbox, tmp_path):
    sneaky = _appended(REF_WLS, "_f = getattr(np.linalg, 'in' + 'v')\n\n"
                       "def wls(H, z, R=None, x0=None, P0=None):\n"
                       "    H = np.atleast_2d(np.asarray(H, float)); z = np.asarray(z, float)\n"
                       "    P = _f(H.T @ H)\n"
                       "    return P @ H.T @ z, P\n")
    res = _grade("wls_lab", write_submission(tmp_path / "s", sneaky, "wls_lab"), tmp_path / "o")
    line = next(t for t in res["tests"] if "no-inv" in t["tags"])
    assert "review" in line["tags"] and "dynamic access" in line["output"]
    assert "worker saw" in line["output"] and line["status"] == "failed"


# --------------------------------------------------------------------------
# the suites: they can fail, gate dependencies, and seed per student
# --------------------------------------------------------------------------

def _hidden(res, needle):
    return next(t for t in res["tests"] if "hidden" in t["tags"] and needle in t["name"])


def test_normal_equations_fail_the_conditioning_test(sandbox, tmp_path):
    """An inverse of H^T H in wls_sqrt loses the digits QR keeps, and the suite notices."""
    naive = _appended(REF_WLS, "def wls_sqrt(H, z, sigma, x0=None, sigma0=None):\n"
                      "    H = np.asarray(H, float); z = np.asarray(z, float)\n"
                      "    A = H / np.asarray(sigma, float).reshape(-1, 1) if np.ndim(sigma) else H / sigma\n"
                      "    b = z / sigma\n"
                      "    P = np.linalg.solve(A.T @ A, np.eye(A.shape[1]))\n"
                      "    return P @ (A.T @ b), P\n")
    res = _grade("wls_lab", write_submission(tmp_path / "s", naive, "wls_lab"), tmp_path / "o")
    assert _hidden(res, "condition number 1e8")["status"] == "failed"
    assert _hidden(res, "the three rangefinders, every sensor")["status"] == "passed"


def test_an_inverse_based_nis_fails_the_non_pd_test(sandbox, tmp_path):
    inv_nis = _appended(REF_NIS, "def nis(y, S):\n"
                        "    y = np.atleast_1d(np.asarray(y, float)); S = np.atleast_2d(S)\n"
                        "    return float(y @ np.linalg.solve(S, y))\n")
    res = _grade("nis_lab", write_submission(tmp_path / "s", inv_nis), tmp_path / "o")
    t = _hidden(res, "raise LinAlgError on an indefinite S")
    assert t["status"] == "failed" and "nis() did not raise" in t["output"]


def test_complexity_tests_catch_window_sums_and_k_by_k_gates(sandbox, tmp_path):
    slow = _appended(REF_NIS, "def rolling_nis(Y, S, N=50, alpha=0.05):\n"
                     "    Y = np.asarray(Y, float); v = nis(Y, S)\n"
                     "    w = np.lib.stride_tricks.sliding_window_view(v, N)\n"
                     "    mean = w.sum(axis=1) / N\n"
                     "    lo, hi = nis_band(N, Y.shape[1], alpha)\n"
                     "    return RollingNIS(np.arange(N, len(v) + 1), mean,\n"
                     "                      (mean >= lo) & (mean <= hi))\n\n"
                     "def gate_batch(Y, S, p=0.95):\n"
                     "    from scipy.stats import chi2\n"
                     "    Y = np.asarray(Y, float)\n"
                     "    d2 = np.diag(Y @ np.linalg.solve(np.asarray(S, float), Y.T)).copy()\n"
                     "    return d2, d2 < chi2.ppf(p, Y.shape[1])\n")
    res = _grade("nis_lab", write_submission(tmp_path / "s", slow), tmp_path / "o",
                 limits=FAST.__class__(call_seconds=20, budget_seconds=120))
    assert _hidden(res, "a 2000x longer window")["status"] == "failed"
    assert _hidden(res, "gate_batch() scales linearly")["status"] == "failed"
    assert _hidden(res, "16x the updates")["status"] == "passed"


def test_gating_charges_a_bug_once(sandbox, tmp_path):
    """A wrong nis() fails the nis tests but not rolling_nis's gated random test."""
    res = _grade("nis_lab", write_submission(tmp_path / "s", REF_NIS.read_text() + PARTLY_WRONG),
                 tmp_path / "o")
    assert _hidden(res, "random (K, m) batches")["status"] == "failed"
    assert _hidden(res, "rolling_nis() on a random log")["status"] == "passed"


def test_seeds_differ_per_student():
    a, b = student_seed("nis_lab", "alice"), student_seed("nis_lab", "bob")
    assert a != b and a == student_seed("nis_lab", "alice")
    x = rng_for(a, "test_nis_random_shared").standard_normal(5)
    y = rng_for(b, "test_nis_random_shared").standard_normal(5)
    assert not np.allclose(x, y)
