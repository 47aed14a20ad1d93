"""nis_lab hidden suite: randomised properties against the reference, and complexity.

Inputs are drawn from ``rng``, which is seeded per student: two students
never see the same numbers, so answers cannot be shared.  Tests of a
function that builds on another one run gated (``student.gated("nis")``):
the student's helper is replaced by the reference, answered over the
channel, so a bug in ``nis`` is charged once, in the nis tests.
"""

import time
from typing import NamedTuple

import numpy as np
import pytest

from course.timing import best_time
from grader.failures import BadAnswer, StudentRaised
from grader.harness import as_array, as_tuple, expect_array, expect_bool, expect_scalar
from grader.suites.common import as_record, spd, spd_stack

ROLLING = ("k", "mean", "inside")


class Ratio(NamedTuple):
    """A cost ratio, and whether it was timed on the worker's CPU clock (else the wall's)."""

    value: float
    cpu: bool

WHITENESS = ("rho1", "threshold", "is_white")


@pytest.mark.grade(points=2, timeout=15,
                   fail="nis() on random batches with a shared S: values wrong")
def test_nis_random_shared(student, ref, rng, credit):
    """nis(): random (K, m) batches against one S, m from 1 to 6"""
    for m in range(1, 7):
        S = spd(rng, m)
        Y = rng.standard_normal((int(rng.integers(3, 40)), m))
        credit.part(1, lambda Y=Y, S=S: expect_array(student.nis(Y, S), ref.nis(Y, S), rtol=1e-8),
                    f"wrong for m = {m}")


@pytest.mark.grade(points=2, timeout=15, fail="nis() with one covariance per update: values wrong")
def test_nis_random_stack(student, ref, rng):
    """nis(): random (K, m) innovations with a (K, m, m) stack of covariances"""
    K, m = int(rng.integers(5, 30)), int(rng.integers(2, 5))
    Y, S = rng.standard_normal((K, m)), spd_stack(rng, K, m)
    expect_array(student.nis(Y, S), ref.nis(Y, S), rtol=1e-8)


@pytest.mark.grade(points=2, timeout=15, fail="whiten(): whitened innovations wrong")
def test_whiten_random(student, ref, rng, credit):
    """whiten(): random innovations; u matches L^-1 y and u @ u is the NIS"""
    m = int(rng.integers(2, 6))
    S, Y = spd(rng, m), rng.standard_normal((12, m))
    U = student.whiten(Y, S)
    credit.part(2, lambda: expect_array(U, ref.whiten(Y, S), rtol=1e-8, atol=1e-12),
                "u differs from L^-1 y with L the lower Cholesky factor")
    credit.part(1, lambda: expect_array(np.einsum("km,km->k", np.asarray(U, float),
                                                  np.asarray(U, float)), ref.nis(Y, S),
                                        rtol=1e-8), "u @ u is not the NIS")


@pytest.mark.grade(points=1, timeout=15, fail="nees(): values wrong on random state errors")
def test_nees_random(student, ref, rng):
    """nees(): random state errors against a random P"""
    n = int(rng.integers(2, 7))
    P, e = spd(rng, n, scale=0.01), rng.standard_normal(n) * 0.1
    expect_scalar(student.nees(e, P), ref.nees(e, P), rtol=1e-8)


@pytest.mark.grade(points=2, timeout=15,
                   fail="nis_band() / nis_band_wh(): edges wrong for random N, m, alpha")
def test_bands_random(student, ref, rng, credit):
    """nis_band() and nis_band_wh(): random window lengths, dimensions and tail probabilities"""
    for i in range(3):
        # one round with a scalar innovation, two with vectors: a bug that shows only when
        # m > 1 (or only when m = 1) costs the same whatever the seed draws
        N, m = int(rng.integers(5, 400)), 1 if i == 0 else int(rng.integers(2, 7))
        alpha = float(rng.uniform(0.01, 0.2))
        z = float(rng.uniform(1.5, 3.0))

        def exact(N=N, m=m, alpha=alpha):
            got = as_tuple(student.nis_band(N, m, alpha), 2, "nis_band")
            lo, hi = ref.nis_band(N, m, alpha)
            expect_scalar(got[0], lo, rtol=1e-6, what="lower edge")
            expect_scalar(got[1], hi, rtol=1e-6, what="upper edge")

        def wh(N=N, m=m, z=z):
            got = as_tuple(student.nis_band_wh(N, m, z), 2, "nis_band_wh")
            lo, hi = ref.nis_band_wh(N, m, z)
            expect_scalar(got[0], lo, rtol=1e-9, what="lower edge")
            expect_scalar(got[1], hi, rtol=1e-9, what="upper edge")

        credit.part(1, exact, "nis_band() wrong")
        credit.part(1, wh, "nis_band_wh() wrong")


@pytest.mark.grade(points=2, timeout=15, fail="rolling_nis(): window means or verdicts wrong")
def test_rolling_random(student, ref, rng, credit):
    """rolling_nis() on a random log (your nis() and nis_band() replaced by the reference)"""
    K, m, N = int(rng.integers(80, 300)), int(rng.integers(1, 4)), int(rng.integers(5, 60))
    S = spd(rng, m)
    Y = rng.multivariate_normal(np.zeros(m), S * rng.uniform(0.5, 2.0), size=K)
    got = as_record(student.gated("nis", "nis_band").rolling_nis(Y, S, N=N), ROLLING,
                    "rolling_nis")
    exp = ref.rolling_nis(Y, S, N=N)
    credit.part(1, lambda: expect_array(got["k"], exp.k, kind="i", what="k"),
                "window end indices wrong")
    mean_ok = credit.part(2, lambda: expect_array(got["mean"], exp.mean, rtol=1e-8),
                          "window means wrong")
    credit.part(1, mean_ok and (lambda: expect_array(got["inside"], exp.inside, kind="b")),
                "inside-band verdicts wrong")


@pytest.mark.grade(points=2, timeout=15,
                   fail="whiteness(): wrong on random logs (the note names the field)")
def test_whiteness_random(student, ref, rng, credit):
    """whiteness(): random white and correlated scalar logs"""
    for phi in (0.0, float(rng.uniform(0.3, 0.9))):
        N = int(rng.integers(30, 300))
        e = rng.standard_normal(N)
        y = np.empty(N)
        y[0] = e[0]
        for i in range(1, N):
            y[i] = phi * y[i - 1] + e[i]

        def one(y=y):
            got = as_record(student.whiteness(y), WHITENESS, "whiteness")
            exp = ref.whiteness(y)
            expect_scalar(got["rho1"], exp.rho1, rtol=1e-8, what="rho1")
            expect_scalar(got["threshold"], exp.threshold, rtol=1e-8, what="threshold")
            expect_bool(got["is_white"], exp.is_white, what="is_white")
        credit.part(1, one, "wrong on a white log" if phi == 0 else "wrong on a correlated log")


@pytest.mark.grade(points=2, timeout=15, fail="whiteness_vec(): per-axis numbers wrong")
def test_whiteness_vec_random(student, ref, rng):
    """whiteness_vec(): whiten, then test each axis (your whiten() and whiteness() replaced by
    the reference)"""
    K, m = int(rng.integers(60, 300)), int(rng.integers(2, 5))
    S = spd(rng, m)
    Y = rng.multivariate_normal(np.zeros(m), S, size=K)
    try:
        got = student.gated("whiten", "whiteness").whiteness_vec(Y, S)
    except StudentRaised:
        # Code written against its own whiteness() -- a tuple in field order, say -- cannot
        # read the reference's record: that one decision is the contract test's to charge,
        # so the numbers are judged with its own whiteness() (whiten() still the reference)
        got = student.gated("whiten").whiteness_vec(Y, S)
    got = as_record(got, WHITENESS, "whiteness_vec")
    exp = ref.whiteness_vec(Y, S)
    expect_array(got["rho1"], exp.rho1, rtol=1e-8, what="rho1")
    expect_scalar(got["threshold"], exp.threshold, rtol=1e-8, what="threshold")
    expect_array(got["is_white"], exp.is_white, kind="b", what="is_white")


@pytest.mark.grade(points=2, timeout=15,
                   fail="gate_batch(): distances or decisions wrong on random batches")
def test_gate_random(student, ref, rng, credit):
    """gate_batch(): random candidates, a random gate probability, shared and stacked S"""
    m, K = int(rng.integers(2, 5)), int(rng.integers(20, 200))
    p = float(rng.uniform(0.8, 0.999))
    S = spd(rng, m)
    Y = rng.standard_normal((K, m)) * 2.0

    def shared():
        got = as_tuple(student.gate_batch(Y, S, p), 2, "gate_batch")
        d2, keep = ref.gate_batch(Y, S, p)
        expect_array(got[0], d2, rtol=1e-8, what="d2")
        expect_array(got[1], keep, kind="b", what="keep")      # counts only with the right d2 above

    def stacked():
        St = spd_stack(rng, K, m)
        got = as_tuple(student.gate_batch(Y, St, p), 2, "gate_batch")
        d2, keep = ref.gate_batch(Y, St, p)
        expect_array(got[0], d2, rtol=1e-8, what="d2")
        expect_array(got[1], keep, kind="b", what="keep")

    credit.part(2, shared, "wrong with one shared S")
    credit.part(1, stacked, "wrong with one S per candidate")


# --------------------------------------------------------------------------
# complexity: scaling ratios of the fastest of five runs, never a raw time
# --------------------------------------------------------------------------
# Charged for cost only: the helpers a timed function builds on are the
# reference's (gated), and a timed answer is checked for its shape, never its
# value (the value tests charge that).  An answer of the wrong shape, or a
# raise, earns nothing: a function that does nothing is not fast.

#: Timed runs per size; each on inputs of its own (see _ratio).
RUNS = 5

#: The small run may cost at most this many times the reference's small run, plus
#: SMALL_SLACK seconds, on the same worker's clock.  Padding the small run is the way to
#: make a superlinear cost look linear: it must bring the small run up to about big / limit,
#: hundreds of times the reference's (the window loop at (128 000, 64 000) costs seconds);
#: honest code that is slow by a constant (a Python loop over rows) stays far inside.
SMALL_FACTOR, SMALL_SLACK = 50.0, 0.02


def _ratio(student, ref, fn, small_inputs, big_inputs, check):
    """Cost ratio big/small of ``fn(student, *args)``: the fastest of RUNS runs of each size,
    each run on its own inputs, in CPU seconds of the student's worker (``student.clock()``:
    counted by the host's kernel, so the load of the grading machine barely moves it; the
    wall clock only where the kernel cannot say).  The fastest run is the least disturbed;
    the thresholds leave a factor of 5 or more on each side between the honest ratio and
    the slow algorithm's.

    Fresh inputs per run: timing one input five times lets code that remembers its
    answers by the input's bytes be timed on the lookups.  And the small run is bounded
    against the reference's on the same small inputs, timed in the same test on this
    process's CPU clock (the reference runs here, in the grader: gated names are answered
    from here too, so the worker's clock cannot see it): a small run padded to flatten the
    ratio fails there.
    ``small_inputs``/``big_inputs`` hold RUNS + 1 argument tuples (the first for the check,
    which also warms the worker's imports)."""
    check(fn(student, *small_inputs[0]), "small")
    check(fn(student, *big_inputs[0]), "big")
    clock = student.clock()

    def timed(who, inputs):
        it = iter(inputs[1:])
        return best_time(lambda: fn(who, *next(it)), RUNS, clock=clock.read)
    big, small = timed(student, big_inputs), timed(student, small_inputs)
    it = iter(small_inputs[1:])
    ref_small = best_time(lambda: fn(ref, *next(it)), RUNS, clock=time.thread_time)
    assert small <= SMALL_FACTOR * ref_small + SMALL_SLACK, (
        f"{fn.__name__}(): the small run costs far more than the reference's on the same "
        "inputs (a padded small run does not make the cost linear)")
    return Ratio(big / max(small, 1e-6), clock.cpu)


def _rolling_check(cases):
    def check(got, which):
        K, N = cases[which]
        got = as_record(got, ROLLING, "rolling_nis (timed run)")
        as_array(got["mean"], (K - N + 1,), "rolling_nis (timed run)")
    return check


def _gate_check(cases):
    def check(got, which):
        got = as_tuple(got, 2, "gate_batch (timed run)")
        as_array(got[0], (cases[which],), "gate_batch (timed run)")
    return check


@pytest.mark.grade(points=2, timeout=60,
                   fail="rolling_nis(): cost grows faster than linearly in the number of updates")
def test_rolling_linear_in_K(student, ref, rng):
    """rolling_nis() scales linearly in K: 16x the updates costs far less than 16^2 x the time"""
    S = spd(rng, 2)
    g = student.gated("nis", "nis_band")
    try:
        r = _rolling_ratio(g, ref, S, rng, (2_000, 50), (32_000, 50))
    except BadAnswer:                   # lists the channel refuses: timed where they fit
        r = _rolling_ratio(g, ref, S, rng, (200, 50), (3_200, 50))
    # linear predicts ~16 (less, with fixed overheads); quadratic predicts ~256
    assert r.value < 64, "rolling_nis() superlinear in K"


@pytest.mark.grade(points=2, timeout=90,
                   fail="rolling_nis(): the window sums cost more than one prefix sum (O(K) "
                        "whatever N: no loop over the windows)")
def test_rolling_prefix_sums(student, ref, rng):
    """rolling_nis() with prefix sums: K and N both 128x larger cost no more than K's growth"""
    S = spd(rng, 2)
    g = student.gated("nis", "nis_band")
    try:
        r = _rolling_ratio(g, ref, S, rng, (1_000, 500), (128_000, 64_000))
        limit = 32 if r.cpu else 128
    except BadAnswer:                   # lists the channel refuses: timed where they fit
        r, limit = _rolling_ratio(g, ref, S, rng, (100, 50), (6_400, 3_200)), 64
    # Prefix sums are O(K): at most 128x, far less in practice, fixed costs dominating the
    # small run.  A loop over the windows, even one summing each window in C, pays
    # (K - N + 1) N additions: 128x the windows at ~10x the cost each.  On the worker's CPU
    # clock (this machine, 2 cores): honest 2.6-6.2, a Python loop 249-450, a C-level
    # window sum 390-520, the same whether the machine was idle or running four busy loops
    # beside the grade; the wall clock (kernels without the counters) put an honest ratio
    # at 128 under load and a C window sum at 225, so there the limit sits at the honest
    # asymptote.  At the list sizes no limit separates them (honest 4.6, a loop 7.8): the
    # record's type is charged by the contract test, and a loop returning lists goes
    # uncharged here.
    assert r.value < limit, "rolling_nis() window cost grows with N"


def _rolling_ratio(g, ref, S, rng, small, big):
    """Time ratio of rolling_nis() at (K, N) = big against small, each answer's shape checked.

    A record of three fields of K - N + 1 entries must stay within the channel's 10 000
    entries a message when it arrives as lists: the fallback sizes above do."""
    check = _rolling_check({"small": small, "big": big})
    return _ratio(g, ref, rolling_nis, _inputs(rng, small[0], 2, S, small[1]),
                  _inputs(rng, big[0], 2, S, big[1]), check)


def rolling_nis(who, Y, S, N):
    return who.rolling_nis(Y, S, N=N)


def gate_batch(who, Y, S):
    return who.gate_batch(Y, S)


def _inputs(rng, K, m, *rest):
    """RUNS + 1 argument tuples, each with its own random (K, m) log."""
    return [(rng.standard_normal((K, m)), *rest) for _ in range(RUNS + 1)]


@pytest.mark.grade(points=2, timeout=60,
                   fail="gate_batch(): cost grows faster than linearly in the batch size")
def test_gate_linear_in_K(student, ref, rng):
    """gate_batch() scales linearly in K (no K x K intermediate such as diag(Y S^-1 Y^T))"""
    S = spd(rng, 3)
    g = student.gated("nis")
    try:
        r = _gate_ratio(g, ref, S, rng, 1_000, 16_000)
    except BadAnswer:
        # an answer the channel refuses at 16 000 rows (lists: more than its 10 000 entries a
        # message) is timed where it fits; the type is the contract test's to charge
        r = _gate_ratio(g, ref, S, rng, 300, 4_800)
    assert r.value < 64, "gate_batch() superlinear in K"


def _gate_ratio(g, ref, S, rng, small, big):
    check = _gate_check({"small": small, "big": big})
    return _ratio(g, ref, gate_batch, _inputs(rng, small, 3, S), _inputs(rng, big, 3, S),
                  check)
