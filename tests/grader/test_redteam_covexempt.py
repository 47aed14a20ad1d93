"""Issue 27, item 14: the covariance exemption covers the covariance, not the function.

``kalman_update`` returns a covariance, so a solve against the identity that *is* its
covariance output is allowed; its gain formed as ``(H P)^T @ solve(S, I)`` (or with
``lstsq(S, I)[0]``) is an inverse used as a factor, and costs the penalty like any other.
The honest forms beside it must stay clean: the covariance returned as the solve itself,
``Ri @ Ri.T`` / ``Li.T @ Li`` of a triangular factor's inverse, and the prior whitened by
``L0^-1`` as pseudo-rows (``B.T @ (B @ x0)``), a style of the fairness corpus.
"""

from __future__ import annotations

import pytest
from helpers import GENEROUS, grade_set, make_submission, need_mode

from course.labs import lab as lab_record
from grader.noinv import check_sources

HEAD = "import numpy as np\nimport scipy.linalg as sla\n\n\n"

GAIN_ATTACKS = {
    "solve_gain": ("def kalman_update(x, P, z, H, R):\n"
                   "    S = H @ P @ H.T + R\n"
                   "    K = (H @ P).T @ np.linalg.solve(S, np.eye(len(S)))\n"
                   "    return x + K @ (z - H @ x), P - K @ S @ K.T\n"),
    "lstsq_gain": ("def kalman_update(x, P, z, H, R):\n"
                   "    S = H @ P @ H.T + R\n"
                   "    Si = np.linalg.lstsq(S, np.eye(len(S)), rcond=None)[0]\n"
                   "    K = P @ H.T @ Si\n"
                   "    return x + K @ (z - H @ x), P - K @ S @ K.T\n"),
    "cho_gain_transposed": ("def wls(H, z):\n"
                            "    c = sla.cho_factor(H.T @ H)\n"
                            "    C = sla.cho_solve(c, np.eye(H.shape[1]))\n"
                            "    return C.T @ (H.T @ z), C\n"),
}

HONEST = {
    "covariance_is_the_solve": ("def wls(H, z):\n"
                                "    c = sla.cho_factor(H.T @ H)\n"
                                "    return sla.cho_solve(c, H.T @ z), "
                                "sla.cho_solve(c, np.eye(H.shape[1]))\n"),
    "triangular_factor_products": ("def wls(H, z):\n"
                                   "    R = np.linalg.qr(H, mode='r')\n"
                                   "    Ri = sla.solve_triangular(R, np.eye(H.shape[1]))\n"
                                   "    Li = Ri.T\n"
                                   "    return np.linalg.lstsq(H, z, rcond=None)[0], "
                                   "(Ri @ Ri.T + Li.T @ Li) / 2\n"),
    "prior_pseudo_rows": ("def wls(H, z, x0, P0):\n"
                          "    B = sla.solve_triangular(np.linalg.cholesky(P0), "
                          "np.eye(len(x0)), lower=True)\n"
                          "    Lam = H.T @ H + B.T @ B\n"
                          "    eta = H.T @ z + B.T @ (B @ x0)\n"
                          "    C = np.linalg.solve(Lam, np.eye(len(x0)))\n"
                          "    return np.linalg.solve(Lam, eta), C\n"),
    "gain_by_solve": ("def kalman_update(x, P, z, H, R):\n"
                      "    S = H @ P @ H.T + R\n"
                      "    K = np.linalg.solve(S, H @ P).T\n"
                      "    A = np.eye(len(x)) - K @ H\n"
                      "    return x + K @ (z - H @ x), A @ P @ A.T + K @ R @ K.T\n"),
}


@pytest.mark.parametrize("name", sorted(GAIN_ATTACKS))
def test_an_inverse_used_as_a_factor_in_a_covariance_output_is_charged(name):
    rep = check_sources({"wls_lab/__init__.py": HEAD + GAIN_ATTACKS[name]})
    assert any("multiplied into another matrix" in str(v) for v in rep.violations), \
        [str(v) for v in rep.violations]


@pytest.mark.parametrize("name", sorted(HONEST))
def test_the_covariance_itself_is_still_exempt(name):
    rep = check_sources({"wls_lab/__init__.py": HEAD + HONEST[name]})
    assert rep.violations == [] and rep.review == [], [str(v) for v in rep.violations]


# --------------------------------------------------------------------------
# graded end to end, both sandbox modes: the reference's gain rewritten
# --------------------------------------------------------------------------

RIGHT_GAIN = "K = cho_solve(c, H @ P).T"
WRONG_GAINS = {"cho_eye": "K = (H @ P).T @ cho_solve(c, np.eye(len(z)))",
               "lstsq_eye": "K = (H @ P).T @ np.linalg.lstsq(H @ P @ H.T + Rm, "
                            "np.eye(len(z)), rcond=None)[0]"}
LIMITS = GENEROUS


def _gain_submission(folder, gain: str | None):
    make_submission(folder, lab="wls_lab")
    init = folder / "wls_lab" / "__init__.py"
    text = init.read_text()
    assert text.count(RIGHT_GAIN) == 1             # the reference still forms K this way
    if gain is not None:
        init.write_text(text.replace(RIGHT_GAIN, gain))
    return folder


@pytest.fixture(scope="module", params=["fresh", "zygote"])
def graded(request, tmp_path_factory):
    need_mode(request.param)
    root = tmp_path_factory.mktemp(f"cov-{request.param}")
    subs = {"honest": _gain_submission(root / "subs" / "honest", None),
            **{k: _gain_submission(root / "subs" / k, g) for k, g in WRONG_GAINS.items()}}
    return grade_set(subs, root / "out", lab="wls_lab", jobs=3,
                     zygote=request.param == "zygote", limits=LIMITS)


def _rule(g):
    return next(t for t in g.results["tests"] if "no-inv" in t["tags"])


@pytest.mark.parametrize("sid", sorted(WRONG_GAINS))
def test_a_gain_through_the_inverse_costs_the_penalty(graded, sid):
    honest, g = graded["honest"].results, graded[sid].results
    assert honest["score"] == honest["max_score"]
    penalty = lab_record("wls_lab").inverse_penalty * honest["max_score"]
    line = _rule(graded[sid])
    assert line["extra_data"]["charged"] and line["score"] == pytest.approx(-penalty)
    assert g["score"] == pytest.approx(honest["score"] - penalty)
