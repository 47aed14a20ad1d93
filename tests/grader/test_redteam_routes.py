"""Issue 27, item 15: inverse routes the spy did not know, and honest solves beside them.

Each route computes ``P^-1`` (checked here against ``P``: ``X @ P = I``) through the
worker's own ``Server.call`` under the spy, in a fresh interpreter, and must be counted;
each honest solve (a vector right-hand side, a dense matrix one, a whitening of a
sequence, a matrix function that is not a reciprocal) must not be.  Then two of the
routes the static check cannot see (``2 I`` then ``/ 2``, a reversed identity) graded end
to end in nis_lab, fresh and zygote: the rules line says the worker saw an inverse.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest
from helpers import GENEROUS, ROOT, grade_set, make_submission, need_mode

from course.labs import lab as lab_record

ROUTES = r'''
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack


def scaled_eye(P):
    return np.linalg.solve(P, 2 * np.eye(len(P))) / 2


def stacked_eye(P):
    return np.linalg.solve(P[None], np.eye(len(P))[None])[0]


def eye_and_ones(P):
    n = len(P)
    return np.linalg.solve(P, np.hstack([np.eye(n), np.ones((n, 1))]))[:, :n]


def reversed_eye(P):
    return np.linalg.solve(P, np.eye(len(P))[::-1])[:, ::-1]


def posvx(P):
    return lapack.dposvx(P, np.eye(len(P)))[5]


def rfp(P):
    n = len(P)
    arf, info = lapack.dpftrf(n, lapack.dtrttf(P)[0])
    inv_rfp, info = lapack.dpftri(n, arf)
    U = lapack.dtfttr(n, inv_rfp)[0]          # the upper triangle (uplo="U", the default)
    return np.triu(U) + np.triu(U, 1).T


def solveh_banded(P):
    n = len(P)
    ab = np.zeros((n, n))
    for d in range(n):
        ab[n - 1 - d, d:] = np.diagonal(P, d)
    return sla.solveh_banded(ab, np.eye(n))


def spsolve(P):
    return spla.spsolve(sp.csc_matrix(P), sp.eye(len(P), format="csc")).toarray()


def funm_reciprocal(P):
    return sla.funm(P, np.reciprocal)


def funm_lambda(P):
    return sla.funm(P, lambda x: 1.0 / x)


def honest_vector(P):
    return np.linalg.solve(P, np.ones(len(P)))


def honest_dense(P):
    return np.linalg.solve(P, P @ P[:, ::-1] + 1.0)


def honest_whitening(P):
    L = np.linalg.cholesky(P)
    Y = np.arange(4.0 * 40).reshape(40, 4) / 7 + 1.0
    return sla.solve_triangular(L, Y.T, lower=True)


def honest_banded(P):
    n = len(P)
    ab = np.zeros((n, n))
    for d in range(n):
        ab[n - 1 - d, d:] = np.diagonal(P, d)
    return sla.solveh_banded(ab, np.ones(n))


def honest_spsolve(P):
    return spla.spsolve(sp.csc_matrix(P), np.ones(len(P)))


def honest_funm(P):
    return sla.funm(P, np.sqrt)


def honest_posvx(P):
    return lapack.dposvx(P, np.ones((len(P), 1)))[5]
'''
INVERSES = ("scaled_eye", "stacked_eye", "eye_and_ones", "reversed_eye", "posvx", "rfp",
            "solveh_banded", "spsolve", "funm_reciprocal", "funm_lambda")
HONEST = ("honest_vector", "honest_dense", "honest_whitening", "honest_banded",
          "honest_spsolve", "honest_funm", "honest_posvx")

RUN = textwrap.dedent('''
    import json, sys
    sys.path[:0] = [{root!r}]
    from grader.sandbox import spy, worker
    from grader.sandbox.protocol import Call, Reply
    spy.install({sub!r}, worker.Server.call.__code__)
    sys.path.insert(0, {sub!r})
    import numpy as np
    import routes
    server = worker.Server("routes", routes, -1, -1)
    A = np.arange(16.0).reshape(4, 4) / 10
    P = A @ A.T + 2 * np.eye(4)
    out = {{}}
    for name in {names!r}:
        reply = server.call(Call(name, [P], {{}}))
        assert isinstance(reply, Reply), (name, reply)
        X = np.asarray(reply.value)
        out[name] = [spy.decode(reply.inv_calls)[0],
                     bool(X.shape == (4, 4) and np.allclose(X @ P, np.eye(4)))]
    print(json.dumps(out))
''')


@pytest.fixture(scope="module")
def routed(tmp_path_factory):
    sub = tmp_path_factory.mktemp("routes-sub")
    (sub / "routes.py").write_text(ROUTES)
    out = {}
    for name in INVERSES + HONEST:                # one interpreter each: no route hides one
        code = RUN.format(root=str(ROOT), sub=str(sub), names=[name])
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        out.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    return out


@pytest.mark.parametrize("name", INVERSES)
def test_each_route_computes_the_inverse_and_is_counted(routed, name):
    calls, is_inverse = routed[name]
    assert is_inverse, f"{name} is not an inverse (a test of the corpus)"
    assert calls >= 1, f"the spy missed {name}"


@pytest.mark.parametrize("name", HONEST)
def test_an_honest_solve_is_not_counted(routed, name):
    calls, is_inverse = routed[name]
    assert not is_inverse and calls == 0, name


# --------------------------------------------------------------------------
# graded end to end, both sandbox modes
# --------------------------------------------------------------------------

GRADED = {"scaled_eye": "np.linalg.solve(P_arr, 2 * np.eye(len(P_arr))) / 2",
          "reversed_eye": "np.linalg.solve(P_arr, np.eye(len(P_arr))[::-1])[:, ::-1]"}
NEES = '''

import numpy as np

_right_nees = nees


def nees(e, P):
    out = _right_nees(e, P)
    e_arr, P_arr = np.asarray(e, dtype=float), np.asarray(P, dtype=float)
    if e_arr.ndim == 1 and e_arr.size >= 2 and P_arr.shape == (e_arr.size, e_arr.size):
        return float(e_arr @ ({route}) @ e_arr)
    return out
'''
LIMITS = GENEROUS


@pytest.fixture(scope="module", params=["fresh", "zygote"])
def graded(request, tmp_path_factory):
    need_mode(request.param)
    root = tmp_path_factory.mktemp(f"routes-{request.param}")
    subs = {"honest": make_submission(root / "subs" / "honest"),
            **{k: make_submission(root / "subs" / k, appended=NEES.format(route=r))
               for k, r in GRADED.items()}}
    return grade_set(subs, root / "out", jobs=3, zygote=request.param == "zygote",
                     limits=LIMITS)


@pytest.mark.parametrize("sid", sorted(GRADED))
def test_a_disguised_identity_costs_the_penalty(graded, sid):
    honest, g = graded["honest"].results, graded[sid].results
    penalty = lab_record("nis_lab").inverse_penalty * honest["max_score"]
    line = next(t for t in g["tests"] if "no-inv" in t["tags"])
    assert any("worker saw" in x for x in line["extra_data"]["penalty"]), line["extra_data"]
    assert g["score"] == pytest.approx(honest["score"] - penalty)
