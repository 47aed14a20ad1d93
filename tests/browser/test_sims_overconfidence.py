"""The Overconfidence Meter in the browser: every readout equals the model's, draw for draw.

Settings: the lesson's, the four it walks through (Q ratio 0.06 and its 0.02
minimum, correlation 0.9 and 0.5), and the edges of every control.
"""

from __future__ import annotations

from simharness import assert_readouts_match, check_parity, cli, read_params, read_readouts

NAME = "overconfidence-meter"
LESSON = {"q_ratio": 1.0, "rho": 0.0, "N": 50, "seed": 0}
SETTINGS = [
    LESSON,
    dict(LESSON, q_ratio=0.06),                       # cause 1
    dict(LESSON, q_ratio=0.02),                       # the slider's minimum
    dict(LESSON, rho=0.9),                            # cause 2
    dict(LESSON, rho=0.5),                            # the dangerous middle
    dict(LESSON, q_ratio=0.06, N=500, seed=3),        # the long window
    {"q_ratio": 3.0, "rho": 0.95, "N": 1000, "seed": 4294967295},   # every maximum
    {"q_ratio": 0.02, "rho": 0.0, "N": 25, "seed": 12345},          # the minima
]


def test_readouts_match_the_model_at_the_lessons_settings_and_the_edges(sim_page):
    w, root = sim_page(NAME)
    for params in SETTINGS:
        check_parity(root, NAME, params)


def test_new_noise_draw_moves_to_the_next_seed_and_stays_in_step(sim_page):
    w, root = sim_page(NAME)
    check_parity(root, NAME, dict(LESSON, q_ratio=0.06))
    for _ in range(3):
        root.get_by_role("button", name="New noise draw").click()
        shown = read_params(root, LESSON)
        assert_readouts_match(read_readouts(root), cli(NAME, shown), f"after a redraw, at {shown}")
    assert shown["seed"] == 3


def test_the_verdict_is_shown_and_coloured_by_both_tests(sim_page):
    w, root = sim_page(NAME)
    check_parity(root, NAME, dict(LESSON, rho=0.9))
    verdict = root.locator('[data-readout="verdict"]')
    expected = cli(NAME, dict(LESSON, rho=0.9))
    assert verdict.inner_text() == expected["verdict"]
    bad = expected["nis_state"] != "inside" or expected["white"] != "white"
    assert ("bad" in verdict.get_attribute("class").split()) == bad
