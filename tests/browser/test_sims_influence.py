"""Influence Functions in the browser: every value at r equals the model's.

Settings: the lesson's (delta 1, c 1, r 3), its walk-through (the marker
dragged out to r = 10), the two kinks (r = delta, where Huber turns linear,
and r = c, where Cauchy's pull peaks), r = 0, the 95 % constants as the
sliders reach them, and the controls' edges.
"""

from __future__ import annotations

from simharness import check_parity, cli, read_readouts

NAME = "influence-functions"
LESSON = {"delta": 1.0, "c": 1.0, "r": 3.0}
SETTINGS = [
    LESSON,
    dict(LESSON, r=10.0),                             # "drag the residual marker out to r = 10"
    dict(LESSON, r=-10.0),
    dict(LESSON, r=0.0),
    dict(LESSON, r=1.0),                              # r = delta = c
    {"delta": 2.0, "c": 0.5, "r": 0.5},               # r = c
    {"delta": 1.35, "c": 2.4, "r": 10.0},             # the 95 % constants, as the sliders step
    {"delta": 0.1, "c": 5.0, "r": -10.0},             # the edges
    {"delta": 5.0, "c": 0.1, "r": 10.0},
]


def test_readouts_match_the_model_at_the_lessons_settings_and_the_edges(sim_page):
    w, root = sim_page(NAME)
    for params in SETTINGS:
        check_parity(root, NAME, params)


def test_three_panels_of_three_curves_each_mark_r(sim_page):
    """rho, psi and w panels, one curve per kernel, and on each the three markers at r."""
    w, root = sim_page(NAME)
    check_parity(root, NAME, dict(LESSON, r=10.0))
    panels = root.locator(".sim-plot svg")
    assert panels.count() == 3
    for i in range(3):
        assert panels.nth(i).locator("path").count() == 3
        assert panels.nth(i).locator("circle").count() == 3


def test_the_marker_at_ten_shows_least_squares_off_the_psi_panel(sim_page):
    """At r = 10 the least-squares pull (10) leaves the psi panel; the page says where it went."""
    w, root = sim_page(NAME)
    check_parity(root, NAME, dict(LESSON, r=10.0))
    assert float(read_readouts(root)["l2_psi"]) == cli(NAME, dict(LESSON, r=10.0))["l2_psi"] == 10.0
    psi_panel = root.locator(".sim-plot svg").nth(1)
    assert "\u2191 10.00" in psi_panel.text_content()
