"""The Information Stacking Bench in the browser: every readout equals the model's.

Settings: the lesson's (WLS, ultrasonic sigma 1.00 m, prior 9.50 +- 0.20 m),
its three things to try (OLS at any sigma, WLS at 0.10 m, MAP with a 0.05 m
prior), and the controls' edges.  OLS shows no sigma: ``None`` on both sides.
"""

from __future__ import annotations

from simharness import check_parity, read_readouts

NAME = "information-stacking"
LESSON = {"estimator": "WLS", "sigma_ultrasonic": 1.0, "prior_mean": 9.5, "prior_sigma": 0.2}
SETTINGS = [
    LESSON,
    dict(LESSON, estimator="OLS"),
    dict(LESSON, estimator="OLS", sigma_ultrasonic=0.1),
    dict(LESSON, sigma_ultrasonic=0.1),
    dict(LESSON, estimator="MAP", prior_sigma=0.05),
    dict(LESSON, estimator="MAP", prior_sigma=0.01, prior_mean=12.0),
    {"estimator": "MAP", "sigma_ultrasonic": 0.05, "prior_mean": 8.0, "prior_sigma": 2.0},
    {"estimator": "WLS", "sigma_ultrasonic": 3.0, "prior_mean": 8.0, "prior_sigma": 0.01},
]


def test_readouts_match_the_model_at_the_lessons_settings_and_the_edges(sim_page):
    w, root = sim_page(NAME)
    for params in SETTINGS:
        check_parity(root, NAME, params)


def test_ols_cannot_hear_the_ultrasonic_sigma(sim_page):
    """The lesson's first thing to try, through the DOM: the OLS estimate does not move."""
    w, root = sim_page(NAME)
    values = set()
    for s in (0.05, 1.0, 3.0):
        check_parity(root, NAME, dict(LESSON, estimator="OLS", sigma_ultrasonic=s))
        dom = read_readouts(root)
        values.add(dom["estimate"])
        assert dom["sigma"] == "null"
    assert len(values) == 1
