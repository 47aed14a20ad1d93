"""The Estimator Decision Tree in the browser: every readout equals the model's, string for string.

Settings: all sixteen combinations of the four answers (the tree has twelve
leaves; the four combinations with ``outliers = no, heavy = yes`` reach the
same leaves as ``heavy = no``, because the question is not asked).
"""

from __future__ import annotations

import itertools

import pytest
from simharness import check_parity, cli, read_readouts

NAME = "decision-tree"
QUESTIONS = ("outliers", "heavy", "unequal", "prior")
COMBOS = [dict(zip(QUESTIONS, c, strict=True))
          for c in itertools.product(("no", "yes"), repeat=4)]


def test_readouts_match_the_model_at_every_combination(sim_page):
    w, root = sim_page(NAME)
    for params in COMBOS:
        check_parity(root, NAME, params)


@pytest.mark.parametrize("params", [COMBOS[0], COMBOS[-1],
                                    {"outliers": "yes", "heavy": "no", "unequal": "yes",
                                     "prior": "no"}])
def test_the_canvas_lights_the_leaf_the_answers_reach(sim_page, params):
    """One leaf box is filled, the model's; the lit edges are one per question asked."""
    w, root = sim_page(NAME)
    check_parity(root, NAME, params)
    want = cli(NAME, params)
    leaves = root.locator("svg rect[data-leaf]")
    assert leaves.count() == 12
    lit = [leaves.nth(i).get_attribute("data-leaf") for i in range(12)
           if leaves.nth(i).get_attribute("stroke-width") == "2.5"]
    assert lit == [want["leaf"]] == [read_readouts(root)["leaf"]]
    edges = root.locator('svg line[stroke="#e8710a"]')
    assert edges.count() == int(want["depth"])


def test_the_heavy_question_is_dimmed_when_it_is_not_asked(sim_page):
    w, root = sim_page(NAME)
    label = root.locator('label[for="' + root.locator('[data-param="heavy"]').get_attribute("id")
                         + '"]')
    check_parity(root, NAME, dict(COMBOS[0], heavy="yes"))
    assert read_readouts(root)["heavy"] == "skipped"
    assert label.evaluate("e => e.style.opacity") == "0.5"
    check_parity(root, NAME, dict(COMBOS[0], outliers="yes", heavy="yes"))
    assert read_readouts(root)["heavy"] == "yes"
    assert label.evaluate("e => e.style.opacity") == ""
