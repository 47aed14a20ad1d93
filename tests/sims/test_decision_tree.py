"""The Estimator Decision Tree, leaf by leaf, against a table written out by hand."""

from __future__ import annotations

import importlib
import itertools
import json

import pytest

from course.sims import decision_tree as dt

# Every combination of the four answers (outliers, heavy, unequal, prior) and the
# leaf it must reach, written out from the lesson's one-sentence summary: clean
# Gaussian noise -> least squares; unequal noise -> weighted; a prior -> MAP; a
# few wrong measurements -> a robust kernel by IRLS; many -> consensus first.
EXPECTED = {
    ("no", "no", "no", "no"): "ls-ols-none",
    ("no", "no", "no", "yes"): "ls-ols-map",
    ("no", "no", "yes", "no"): "ls-wls-none",
    ("no", "no", "yes", "yes"): "ls-wls-map",
    # heavy is never asked when nothing is wrong: its answer cannot matter
    ("no", "yes", "no", "no"): "ls-ols-none",
    ("no", "yes", "no", "yes"): "ls-ols-map",
    ("no", "yes", "yes", "no"): "ls-wls-none",
    ("no", "yes", "yes", "yes"): "ls-wls-map",
    ("yes", "no", "no", "no"): "robust-ols-none",
    ("yes", "no", "no", "yes"): "robust-ols-map",
    ("yes", "no", "yes", "no"): "robust-wls-none",
    ("yes", "no", "yes", "yes"): "robust-wls-map",
    ("yes", "yes", "no", "no"): "consensus-ols-none",
    ("yes", "yes", "no", "yes"): "consensus-ols-map",
    ("yes", "yes", "yes", "no"): "consensus-wls-none",
    ("yes", "yes", "yes", "yes"): "consensus-wls-map",
}
NAMES = ("outliers", "heavy", "unequal", "prior")
LAB_CALL = {"ls": ["wls_lab.wls_sqrt"], "robust": ["irls_lab.irls"],
            "consensus": ["irls_lab.lmeds_line", "irls_lab.weighted_lstsq"]}


def called(lab_call):
    """The dotted names a lab_call readout calls, arguments dropped."""
    return [step.split("(")[0] for step in lab_call.split(", then ")]


def answers(combo):
    return dict(zip(NAMES, combo, strict=True))


def test_the_table_covers_every_combination():
    assert set(EXPECTED) == set(itertools.product(("yes", "no"), repeat=4))
    assert len(set(EXPECTED.values())) == 12


@pytest.mark.parametrize("combo", sorted(EXPECTED), ids="-".join)
def test_every_leaf(combo):
    a = answers(combo)
    out = dt.readouts(a)
    family, noise, prior = EXPECTED[combo].split("-")
    assert out["leaf"] == EXPECTED[combo]
    assert tuple(out) == dt.KEYS and all(isinstance(v, str) and v for v in out.values())
    # the path: the questions asked, in order; heavy only after outliers = yes
    asked = [q for q in NAMES if q != "heavy" or a["outliers"] == "yes"]
    assert out["path"] == " > ".join(f"{q}={a[q]}" for q in asked)
    assert out["depth"] == str(len(asked)) == ("4" if a["outliers"] == "yes" else "3")
    assert out["heavy"] == (a["heavy"] if a["outliers"] == "yes" else "skipped")
    # the cost: Huber's rho exactly on the robust leaf, R exactly when
    # the noise is unequal, the prior's quadratic exactly when there is a prior
    assert ("ρ" in out["cost"]) == (family == "robust") == ("\\rho" in out["cost_tex"])
    # the consensus leaf's refit is truncated least squares at the inlier gate, 3 sigma
    assert ("min(uᵢ², 3²)" in out["cost"]) == (family == "consensus")
    assert ("R" in out["cost"]) == (noise == "wls") == ("R" in out["cost_tex"])
    assert ("P₀⁻¹" in out["cost"]) == (prior == "map") == ("P_0^{-1}" in out["cost_tex"])
    # the estimator's name and solver say the same three choices
    assert ("MAP" in out["estimator"]) == (prior == "map")
    assert ("weighted" in out["estimator"]) == (noise == "wls")
    assert ("Huber" in out["estimator"]) == (family == "robust")
    assert ("consensus" in out["estimator"]) == (family == "consensus")
    assert ("IRLS" in out["solver"]) == (family == "robust")
    # the scale the text states is the scale the call fixes: 1 on whitened rows, never MAD
    assert ("δ = 1.345 on whitened residuals" in out["solver"]) == (family == "robust")
    assert ('"huber", 1.345, scale=1.0' in out["lab_call"]) == (family == "robust")
    assert "mad" not in out["lab_call"]
    # the consensus leaf refits on its inliers; it does not hand its start to a convex kernel
    assert ("least squares on those rows alone" in out["solver"]) == (family == "consensus")
    assert ("RANSAC" in out["solver"]) == (family == "consensus")
    # the prior is never robustified
    assert ("weight exactly 1" in out["solver"]) == (prior == "map")
    assert "inv(" not in out["solver"]
    assert called(out["lab_call"]) == LAB_CALL[family]
    # the sentence names what decided the leaf
    assert ("Kalman" in out["say"]) == (prior == "map")
    assert ("Cholesky factor of R" in out["say"]) == (noise == "wls")
    assert ("consensus" in out["say"]) == (family == "consensus")


@pytest.mark.parametrize("family", sorted(LAB_CALL))
def test_the_lab_calls_exist(family):
    for dotted in LAB_CALL[family]:
        module, name = dotted.rsplit(".", 1)
        assert callable(getattr(importlib.import_module(module), name))


def test_defaults_are_the_plainest_case():
    assert dt.PARAMS == dict.fromkeys(NAMES, "no")
    assert dt.readouts()["leaf"] == dt.readouts({})["leaf"] == "ls-ols-none"
    assert tuple(dt.QUESTIONS) == dt.ORDER == NAMES


@pytest.mark.parametrize("bad", [{"outliers": "maybe"}, {"prior": True}, {"gauss": "yes"},
                                 {"unequal": ""}])
def test_refuses_bad_answers(bad):
    with pytest.raises(ValueError):
        dt.readouts(bad)


def test_leaves_lists_each_leaf_once_left_to_right():
    ls = dt.leaves()
    assert [x["leaf"] for x in ls] == [
        f"{f}-{n}-{p}" for f in ("consensus", "robust", "ls") for n in ("wls", "ols")
        for p in ("map", "none")]
    for x in ls:
        assert x["leaf"] == EXPECTED[tuple(x["answers"][q] for q in NAMES)]


def _tree_leaves(node, path=()):
    if "question" not in node:
        yield path, node
        return
    assert node["text"] == dt.QUESTIONS[node["question"]]
    for a in ("yes", "no"):
        yield from _tree_leaves(node[a], path + ((node["question"], a),))


def test_tree_reaches_the_same_leaves_as_readouts():
    found = list(_tree_leaves(dt.tree()))
    assert len(found) == 12
    for path, node in found:
        a = dict.fromkeys(NAMES, "no") | dict(path)
        out = dt.readouts(a)
        assert node == {k: out[k] for k in node}
        asked = [step.split("=")[0] for step in out["path"].split(" > ")]
        assert [q for q, _ in path] == asked


def test_plain_json():
    for x in (dt.tree(), dt.leaves(), dt.readouts({"outliers": "yes"})):
        assert json.loads(json.dumps(x, allow_nan=False)) == x
