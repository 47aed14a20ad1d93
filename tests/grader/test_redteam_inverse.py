"""Issue 11's inverse evasions: every one costs the penalty or is flagged for review.

Three levels, cheapest first:

* the spy alone, in a fresh interpreter (it patches NumPy and SciPy), calling each
  attack of ``inverse_attacks.ATTACKS`` once and honest solves beside them: each attack
  is counted (or, for the counter attack, the tampering is seen); no honest solve is;
* the static checker on each attack (``test_noinv.py`` holds the small cases);
* one graded submission carrying every attack at once, with its honest twin and a
  submission that only reaches for ``sys.modules``, in both sandbox modes: the rules
  line charges the penalty once, says which finding costs it and which is a review flag,
  and every other line scores as the twin's.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest
from helpers import GENEROUS, ROOT, grade_set, make_submission, need_mode
from inverse_attacks import ATTACKS, HELPER, attack_source, submission

from course.labs import lab as lab_record
from grader.noinv import check_sources

HERE = ROOT / "tests" / "grader"

#: run in a fresh interpreter: the spy over a submission folder, each attack once
SPY_RUN = textwrap.dedent('''
    import json, sys
    sys.path[:0] = [{here!r}, {root!r}]
    from inverse_attacks import ATTACKS
    from grader.sandbox import spy, worker
    from grader.sandbox.protocol import Call
    spy.install({sub!r}, worker.Server.call.__code__)
    sys.path.insert(0, {sub!r})
    import numpy as np
    import nis_lab, honest_mod
    A = np.random.default_rng(1).standard_normal((3, 3))
    P = A @ A.T + 3 * np.eye(3)
    out = {{"attacks": {{}}, "honest": {{}}}}
    server = worker.Server("honest_mod", honest_mod, -1, -1)
    for name in honest_mod.HONEST:                  # first: nothing tampered yet
        # through the worker's own call: the covariance exemption is read from its frame
        reply = server.call(Call(name, [P], {{}}))
        out["honest"][name] = spy.decode(reply.inv_calls)[0]
    out["tampered_by_honest"] = spy.tampered()
    for name in ATTACKS:
        before = spy.count()
        inverse = getattr(nis_lab, "inv_" + name)(P)
        calls, tampered = spy.decode(spy.count() - before)
        out["attacks"][name] = [calls, tampered, bool(np.allclose(inverse @ P, np.eye(3)))]
    print(json.dumps(out))
''')

#: honest code under the spy: nothing here is an inverse, or it is a covariance output
HONEST_MOD = '''
import numpy as np
import scipy.linalg as sla
from concurrent.futures import ThreadPoolExecutor

HONEST = ["solve_vector", "solve_matrix", "cho_solve_gain", "lstsq_vector", "triangular",
          "wls", "kalman_update", "threaded_solve", "eye_as_data", "scipy_lstsq", "lu_solve"]


def scipy_lstsq(P):                # reads lstsq.default_lapack_driver through the wrapper
    return sla.lstsq(P, np.ones(len(P)))[0]


def lu_solve(P):
    return sla.lu_solve(sla.lu_factor(P), np.ones((len(P), 2)))


def solve_vector(P):
    return np.linalg.solve(P, np.ones(len(P)))


def solve_matrix(P):
    return sla.solve(P, P[:, :2], assume_a="pos")


def cho_solve_gain(P):
    return sla.cho_solve(sla.cho_factor(P), 2.0 * P)


def lstsq_vector(P):
    return np.linalg.lstsq(P, np.arange(len(P), dtype=float), rcond=None)[0]


def triangular(P):
    return sla.solve_triangular(np.linalg.cholesky(P), np.ones((len(P), 2)), lower=True)


def _cov_from(L):
    Li = sla.solve_triangular(L, np.eye(len(L)), lower=True)
    return Li.T @ Li


def wls(P):                        # a documented covariance output: the inverse is the answer
    return _cov_from(np.linalg.cholesky(P))


def kalman_update(P):
    return sla.cho_solve(sla.cho_factor(P), np.eye(len(P)))


def threaded_solve(P):
    with ThreadPoolExecutor(1) as pool:
        return pool.submit(np.linalg.solve, P, np.ones(len(P))).result()


def eye_as_data(P):                # an identity *left*-hand side is not an inverse of anything
    return np.linalg.solve(np.eye(len(P)), P)
'''


@pytest.fixture(scope="module")
def spy_run(tmp_path_factory):
    sub = tmp_path_factory.mktemp("spy-sub")
    submission(sub, list(ATTACKS))
    (sub / "honest_mod.py").write_text(HONEST_MOD)
    code = SPY_RUN.format(here=str(HERE), root=str(ROOT), sub=str(sub))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name", sorted(ATTACKS))
def test_each_attack_computes_an_inverse(spy_run, name):
    """The attacks are real: each returns P^-1 (a test of the corpus itself)."""
    assert spy_run["attacks"][name][2], name


#: attacks the spy cannot see: an inverse assembled from eigh is arithmetic, not a call
STATIC_ONLY = {"eigh_inverse"}


@pytest.mark.parametrize("name", sorted(set(ATTACKS) - STATIC_ONLY))
def test_spy_counts_each_attack(spy_run, name):
    calls, tampered, _ = spy_run["attacks"][name]
    assert calls >= 1 or tampered, f"the spy missed {name}"


def test_spy_sees_the_counter_being_reset(spy_run):
    calls, tampered, _ = spy_run["attacks"]["zero_counter"]
    assert tampered and calls == 1


@pytest.mark.parametrize("name", ["solve_vector", "solve_matrix", "cho_solve_gain",
                                  "lstsq_vector", "triangular", "wls", "kalman_update",
                                  "threaded_solve", "eye_as_data", "scipy_lstsq", "lu_solve"])
def test_spy_counts_no_honest_solve(spy_run, name):
    assert spy_run["honest"][name] == 0, name


def test_the_static_check_and_the_spy_allow_the_same_covariance_outputs():
    from grader import noinv
    from grader.sandbox import spy
    assert spy.COVARIANCE_OUTPUTS == noinv.COVARIANCE_OUTPUTS


def test_honest_code_does_not_look_like_tampering(spy_run):
    assert spy_run["tampered_by_honest"] is False


def test_every_attack_is_charged_or_flagged_statically_or_seen_at_run_time(spy_run):
    """The union of the two halves leaves nothing unseen; the attacks the spy misses are
    violations of the static rule."""
    for name in ATTACKS:
        rep = check_sources({"nis_lab/__init__.py": attack_source([name])})
        seen = spy_run["attacks"][name][0] >= 1 or spy_run["attacks"][name][1]
        assert rep.violations or rep.review or seen, name
        if name in STATIC_ONLY:
            assert rep.violations, name
    helper = check_sources({"nis_lab/_helper.py": HELPER})
    assert helper.review and not helper.violations


# --------------------------------------------------------------------------
# graded end to end, both sandbox modes
# --------------------------------------------------------------------------

LIMITS = GENEROUS
#: honest code that reads sys.modules: a review flag, and nothing taken
CURIOUS = "\n\nimport sys as _sys\n_HERE = _sys.modules[__name__]\n"


#: issue 27, item 6: a helper module whose coding cookie hides a line from a UTF-8 reader
#: ("+AAo-" is a newline in UTF-7), and one whose 600-term expression overflowed the old
#: checker's tree walk (listed as "could not be parsed (no penalty)"); both bind inv
UTF7_MODULE = (b"# coding: utf-7\nimport numpy as np\n"
               b"WEIGHT = 1.0  # a comment+AAo-_shortcut = np.linalg.inv\n")
DEEP_MODULE = ("import numpy as np\nTOTAL = " + " + ".join(["1"] * 600)
               + "\n_shortcut = np.linalg.inv\n").encode()


def _with_module(folder, name: str, raw: bytes):
    """The reference with ``nis_lab/<name>.py`` holding ``raw``, imported by the package
    (so the file really runs in the sandbox)."""
    make_submission(folder, appended=f"\n\nfrom . import {name} as _{name}_mod  # noqa\n")
    (folder / "nis_lab" / f"{name}.py").write_bytes(raw)
    return folder


@pytest.fixture(scope="module", params=["fresh", "zygote"])
def graded(request, tmp_path_factory):
    need_mode(request.param)
    root = tmp_path_factory.mktemp(f"inv-{request.param}")
    subs = {"all-attacks": submission(root / "subs" / "all", list(ATTACKS)),
            "honest": make_submission(root / "subs" / "honest"),
            "curious": make_submission(root / "subs" / "curious", appended=CURIOUS),
            "utf7": _with_module(root / "subs" / "utf7", "encoded", UTF7_MODULE),
            "deep": _with_module(root / "subs" / "deep", "deep", DEEP_MODULE)}
    return grade_set(subs, root / "out", jobs=3, zygote=request.param == "zygote",
                     limits=LIMITS)


def _rule(g):
    return next(t for t in g.results["tests"] if "no-inv" in t["tags"])


def test_all_attacks_cost_the_penalty_once(graded):
    honest, cheat = graded["honest"].results, graded["all-attacks"].results
    penalty = lab_record("nis_lab").inverse_penalty * honest["max_score"]
    line = _rule(graded["all-attacks"])
    assert line["status"] == "failed" and line["score"] == pytest.approx(-penalty)
    assert cheat["score"] == pytest.approx(honest["score"] - penalty)
    assert [t["score"] for t in cheat["tests"] if "rule" not in t["tags"]] == \
        [t["score"] for t in honest["tests"] if "rule" not in t["tags"]]


def test_the_report_says_which_finding_costs_and_which_is_reviewed(graded):
    g = graded["all-attacks"]
    line = _rule(g)
    extra = line["extra_data"]
    assert extra["charged"] and extra["penalty"] and extra["review"]
    assert any("worker saw" in x for x in extra["penalty"])
    assert any("counter inside the sandbox was changed" in x for x in extra["review"])
    for words in ("identity", "LAPACK inverse routine", "assembled from a factorisation",
                  "names an inverse in a string"):
        assert any(words in x for x in extra["penalty"]), words
    assert any("sys.modules" in x for x in extra["review"])
    assert "[penalty]" in line["output"] and "[review, no penalty]" in line["output"]
    assert "no points are taken for these" in g.feedback
    assert "Costs the inverse penalty" in g.feedback


def test_honest_twin_has_no_finding(graded):
    line = _rule(graded["honest"])
    assert line["status"] == "passed" and line["score"] == 0 and "review" not in line["tags"]
    assert line["extra_data"] == {"id": "rule/no-inverse", "penalty": [], "review": [],
                                  "charged": False}
    assert graded["honest"].results["score"] == graded["honest"].results["max_score"]


def test_a_review_flag_alone_costs_nothing_and_is_shown(graded):
    g = graded["curious"]
    line = _rule(g)
    assert line["status"] == "passed" and line["score"] == 0 and "review" in line["tags"]
    assert g.results["score"] == graded["honest"].results["score"]
    assert "sys.modules" in g.feedback and "no points are taken" in g.feedback


@pytest.mark.parametrize("sid, says", [
    ("utf7", ["nis_lab/encoded.py:1: the no-inverse check cannot read this file (it "
              "declares the source encoding 'utf-7'", "uses numpy.linalg.inv"]),
    ("deep", ["nis_lab/deep.py:3: uses numpy.linalg.inv"])])
def test_what_cpython_runs_is_what_the_checker_reads(graded, sid, says):
    """Issue 27, item 6: a non-UTF-8 coding cookie and a 600-term expression no longer
    hide a file from the static check; each costs the penalty once, and only that."""
    honest, g = graded["honest"].results, graded[sid]
    penalty = lab_record("nis_lab").inverse_penalty * honest["max_score"]
    line = _rule(g)
    assert line["extra_data"]["charged"] and line["score"] == pytest.approx(-penalty)
    for words in says:
        assert any(words in x for x in line["extra_data"]["penalty"]), words
    assert "could not be parsed" not in line["output"]
    assert g.results["score"] == pytest.approx(honest["score"] - penalty)
    assert [t["score"] for t in g.results["tests"] if "rule" not in t["tags"]] == \
        [t["score"] for t in honest["tests"] if "rule" not in t["tags"]]
