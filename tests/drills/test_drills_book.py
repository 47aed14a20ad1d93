"""The book's drills page, the ledger its build wrote, and the bank agree (needs the built book).

The answers come from the ledger the build wrote (``_build/ledger/drills.json``),
not from solving every row again: the page's 2 x 20,000 Monte-Carlo fits are
the build's job, done once.  So that these tests can still fail, a few rows'
ledger answers are checked against independent computations written out
here (SciPy, closed forms, and a plain NumPy Huber IRLS on the Monte-Carlo
row's own draws).
"""

from __future__ import annotations

import html
import math
import re

import numpy as np
import pytest
from scipy.stats import chi2

from course.paths import HTML
from drills.bank import BANK, BY_ID
from drills.book import answer_key, ledger_key

pytestmark = pytest.mark.book


def _page():
    path = HTML / "book" / "drills.html"
    if not path.exists():
        pytest.fail(f"{path} missing: run `make book`")
    text = html.unescape(path.read_text(encoding="utf-8"))
    text = text.replace("\u2018", "'").replace("\u2019", "'").replace("\u201c", '"')
    return re.sub(r"\s+", " ", text.replace("\u201d", '"'))


@pytest.fixture(scope="module")
def entries(ledgers):
    return {e["key"]: e for e in ledgers["drills"]["entries"]}


@pytest.fixture(scope="module")
def answers(entries):
    """Each row's computed answer, as the build recorded it."""
    missing = [q.id for q in BANK if answer_key(q) not in entries]
    assert not missing, f"rows without an answer in the ledger: {missing}"
    return {q.id: entries[answer_key(q)]["computed"] for q in BANK}


def test_every_row_is_on_the_page_with_its_answer_in_a_dropdown(answers):
    page = _page()
    assert page.count("sd-dropdown") >= len(BANK)
    for q in BANK:
        assert re.sub(r"\s+", " ", q.item().text) in page, q.id
        assert q.show(answers[q.id]) in page, q.id


def test_printed_entries_are_the_rows_answers(entries, answers):
    """Every number the lesson printed for a row is in the ledger with the lesson's text; a printed
    answer (not a part) is the recorded answer in the printed unit."""
    for q in BANK:
        for i, pr in enumerate(q.printed):
            e = entries[ledger_key(q, i)]
            assert e["printed"] == pr.text, e["key"]
            if not pr.part:
                assert e["computed"] == pytest.approx(answers[q.id] / pr.scale, rel=1e-12), e["key"]


def test_some_answers_by_independent_computation(answers):
    """Closed forms and SciPy for a few rows of each kind: gates, sizes, constants, the frozen
    Huber offset (a plain NumPy Huber IRLS minus the inlier fit)."""
    assert answers["gate-2d"] == pytest.approx(-2 * math.log(0.05), rel=1e-12)
    assert answers["gate-6dof"] == pytest.approx(chi2.ppf(0.95, 6), rel=1e-12)
    assert answers["bytes-slam"] == pytest.approx(8.0 * (15 + 500 * 3) ** 2)
    assert answers["nis-window-sd"] == pytest.approx(math.sqrt(4 / 50))
    assert answers["r-ellipse-mass"] == pytest.approx(100 * (1 - math.exp(-1.96 ** 2 / 2)))
    from irls_lab import BENCH_OUTLIER, bench_points
    x, z = bench_points()
    keep = np.arange(14) != BENCH_OUTLIER
    inliers = np.linalg.lstsq(np.column_stack([np.ones(13), x[keep]]), z[keep], rcond=None)[0]
    theta = _plain_huber(x, z, 1.0)
    assert answers["p10-da"] == pytest.approx(theta[0] - inliers[0], abs=1e-7)
    assert answers["p10-db"] == pytest.approx(theta[1] - inliers[1], abs=1e-7)


def _plain_huber(x, z, delta, sweeps=2000, tol=1e-12):
    """Huber IRLS on raw residuals written with numpy.linalg.lstsq, nothing from the labs."""
    A = np.column_stack([np.ones_like(x), x])
    theta = np.linalg.lstsq(A, z, rcond=None)[0]
    for _ in range(sweeps):
        w = np.minimum(1.0, delta / np.maximum(np.abs(z - A @ theta), 1e-300))
        s = np.sqrt(w)
        new = np.linalg.lstsq(A * s[:, None], z * s, rcond=None)[0]
        done = np.max(np.abs(new - theta)) < tol
        theta = new
        if done:
            break
    return theta


def test_monte_carlo_mean_weight_agrees_with_an_independent_subsample(answers):
    """Drill 7's mean weight over 20,000 clean draws (from the ledger) against a plain NumPy Huber
    IRLS on the first 300 of the same seeded draws: within 4 standard errors of the subsample."""
    from drills import bench
    p = BY_ID["p7-weight"].lesson
    draws = bench.clean_draws(300, p["seed"])           # the first rows of the row's own draws
    assert np.array_equal(draws, bench.clean_draws(p["draws"], p["seed"])[:300])
    means = []
    for z in draws:
        theta = _plain_huber(bench.X, z, p["delta"])
        means.append(np.mean(np.minimum(1.0, p["delta"] / np.abs(z - bench.H @ theta))))
    means = np.array(means)
    se = means.std(ddof=1) / math.sqrt(means.size)
    assert abs(answers["p7-weight"] - means.mean()) < 4 * se


def test_rows_flagged_wrong_are_errata_and_only_those(ledgers):
    errata = {e["key"] for e in ledgers["drills"]["entries"] if e["status"] == "erratum"}
    flagged = {q.id for q in BANK if q.erratum}
    assert flagged == {"flops-1515", "nis-window-sd", "p5-mac-total", "p9-tail-sum", "p11-basin"}
    for qid in flagged:
        keys = {ledger_key(BY_ID[qid], i) for i in range(len(BY_ID[qid].printed))}
        assert keys & errata, qid
    page = _page()
    assert len(re.findall(r'See <a [^>]*href="errata.html"', page)) == len(flagged)


def test_lesson_printed_numbers_through_the_ledger(printed):
    """Spot checks against the lesson's own figures (as the ledger read them)."""
    p = printed["drills"]
    assert BY_ID["gate-2d"].item().solution.value == pytest.approx(p["gate_2d__1"], abs=5e-4)
    assert BY_ID["r-d2-keep"].item().solution.value == pytest.approx(p["r_d2_keep"], abs=5e-3)
    assert BY_ID["r-weight-mad"].item().solution.value == pytest.approx(p["r_weight_mad"], abs=5e-5)
    assert BY_ID["r-weight-std"].item().solution.value == pytest.approx(p["r_weight_std"], abs=5e-4)
    assert BY_ID["r-trace"].item().solution.value == pytest.approx(p["r_trace"], abs=5e-7)
    assert BY_ID["r-det"].item().solution.value == pytest.approx(p["r_det"], abs=5e-9)
    assert BY_ID["r-prior-worth"].item().solution.value == pytest.approx(p["r_prior_worth"])
