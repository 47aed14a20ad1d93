"""The Estimator Decision Tree: four yes/no questions name the estimator to reach for.

The lesson's Chapter 5 widget.  The reader answers four questions about the
measurements; the tree walks them in a fixed order and lands on a leaf that
names the estimator, the cost it minimises, the solver that minimises it (a
function of the course's lab packages) and the sentence to say.  Everything
here is plain data -- strings only -- so a browser port can copy the tables
and be checked key for key against :func:`readouts`.

The questions, in the order the tree asks them (:data:`QUESTIONS`):

``outliers``  Can a measurement be *wrong*, not merely noisy (a mismatch, a
              reflection, a swapped association)?
``heavy``     Could more than :data:`HEAVY_FRACTION` of them be wrong?  Asked
              only after ``outliers = yes``: with no wrong measurements there
              is nothing to count.
``unequal``   Do the measurements carry different, or correlated, noise
              (``R`` is not ``sigma^2 I``)?
``prior``     Is there a prior estimate with a covariance (the previous state,
              a motion model, a marginalisation prior)?

Each answer is the string ``"yes"`` or ``"no"``.  The leaf is the product of
three independent choices, which is why the tables below are short:

* the *family* -- least squares (no outliers), Huber's M-estimator solved by
  IRLS with the scale fixed (some outliers), or consensus followed by a refit
  on the consensus inliers (many);
* the *data term's whitening* -- ``sigma^2 I`` or a full ``R``;
* the *prior term* -- absent, or added as extra rows that a robust kernel never
  touches (a kernel on the prior makes the estimator forget its own history).

That gives 4 leaves on the ``outliers = no`` side and 8 on the other: 12.

``readouts(params)`` returns one flat dict, with these keys (:data:`KEYS`):

``leaf``        stable identifier, ``"<family>-<noise>-<prior>"``, e.g. ``"robust-wls-map"``
``estimator``   its name
``cost``        the cost it minimises, in plain Unicode
``cost_tex``    the same cost in LaTeX (no delimiters)
``solver``      how to minimise it, without an inverse
``lab_call``    the lab function that does it
``say``         the sentence to say
``path``        the questions asked and their answers, ``"outliers=yes > heavy=no > ..."``
``depth``       how many questions were asked, ``"3"`` or ``"4"`` (a string, like every value)
``heavy``       the answer used for ``heavy``, or ``"skipped"`` when it was not asked

``tree()`` returns the whole tree (every node, every leaf) as nested dicts,
for the chapter's figure and for a front end that draws it.

What the robust leaves run
--------------------------
:func:`fit_line` runs a leaf's recipe on a line, calling the lab as the leaf's
``lab_call`` says: whitened rows (``H/sigma``, ``z/sigma``), so the scale is
fixed at 1 and ``delta = 1.345`` counts standard deviations.  Why the consensus
leaf refits instead of handing its start to Huber: Huber with a fixed scale is
convex, so it has one minimum and every start reaches it; the consensus start
is forgotten.  Measured by :func:`benchmark` (200 seeded trials, N = 40, 40 %
of the points on a second line ``z = 12 - 0.5 x``, the truth ``z = 1 + 2 x``,
sigma = 0.5; the error is ``|theta_hat - theta|``, mean +- SE), and held by
``tests/sims/test_decision_tree_consensus.py``:

==================================================  ==============
the LMedS start alone                               0.275 +- 0.015
Huber, scale fixed, from the LS or the LMedS start  1.39 +- 0.10
Huber, ``scale="mad"`` (what the tree used to run)  3.95 +- 0.10
Cauchy from the LMedS start, scale fixed            0.34 +- 0.02
refit on the consensus inliers (this leaf)          0.171 +- 0.010
==================================================  ==============

With the scale fixed the two starts reach one minimum.  Huber with
``scale="mad"`` from the LMedS start is worse than that start in 200 of 200
trials: it walks back to the minimum least squares leads to.  With a re-estimated MAD scale
the cost is no longer convex (the scale moves with the fit), and the two
starts still agree in 185 of 200 trials.  The
contamination threshold (:data:`HEAVY_FRACTION`) is where Huber's one minimum
drifts: with the same data its error is 0.19, 0.33, 0.58 and 1.39 at 10, 20,
30 and 40 % against the refit's 0.14 to 0.17.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import irls_lab as il
import wls_lab
from course.sims.registry import merge_params

ANSWERS = ("yes", "no")
#: Above this contaminated fraction Huber's single minimum is dragged by the
#: outliers themselves (a convex kernel has no wrong basin to escape; its one
#: basin moves): find the inliers by consensus and refit on them.
HEAVY_FRACTION = "30 %"
#: Huber's constant, in whitened units (95 % efficiency at the Gaussian).
HUBER_DELTA = 1.345
#: IRLS sweeps the robust leaf allows.
HUBER_ITERS = 500
#: The consensus leaf keeps a point as an inlier when its whitened residual to
#: the consensus line is at most this many standard deviations.
INLIER_GATE = 3.0

#: The questions, in the order the tree asks them: id -> the question.
QUESTIONS = {
    "outliers": "Can a measurement be wrong, not merely noisy?",
    "heavy": f"Could more than {HEAVY_FRACTION} of the measurements be wrong?",
    "unequal": "Do the measurements carry different or correlated noise (R is not σ²I)?",
    "prior": "Is there a prior estimate with a covariance?",
}
ORDER = tuple(QUESTIONS)
#: The lesson's widget opens on the plainest case: clean, equal noise, no prior.
PARAMS = {"outliers": "no", "heavy": "no", "unequal": "no", "prior": "no"}

KEYS = ("leaf", "estimator", "cost", "cost_tex", "solver", "lab_call", "say", "path",
        "depth", "heavy")

# ---------------------------------------------------------------------------
# the three choices a leaf is made of
# ---------------------------------------------------------------------------

# family -> (estimator name, solver, lab function, the sentence's first half)
_FAMILY = {
    "ls": {
        "name": "least squares",
        "solver": "QR of the whitened design (never the normal equations' inverse)",
        "lab_call": "wls_lab.wls_sqrt",
        "say": "The noise is Gaussian, so least squares is the maximum-likelihood answer; "
               "the squares come from the exponent.",
    },
    "robust": {
        "name": "Huber M-estimator",
        "solver": "IRLS: weighted QR solves with w = ψ(u)/u, δ = 1.345 on whitened residuals "
                  "(scale fixed at 1, not re-estimated), started from the least-squares fit: "
                  "Huber is convex, so any start reaches its one minimum",
        "lab_call": 'irls_lab.irls(H_w, z_w, "huber", 1.345, scale=1.0, iters=500)',
        "say": "A few measurements are wrong, so I bound their pull with Huber's kernel; IRLS "
               "runs it on the WLS solver I already have, and I log the weights to prove it "
               "engaged.",
    },
    "consensus": {
        "name": "consensus, then a refit on its inliers",
        "solver": "RANSAC or LMedS finds the inliers (k = log(1−p)/log(1−wˢ) draws), "
                  "|u| ≤ 3 on whitened residuals to the consensus fit; then least squares on "
                  "those rows alone (a convex kernel restarted on all rows would forget the start)",
        "lab_call": "irls_lab.lmeds_line(x, z), then irls_lab.weighted_lstsq(H_w, z_w, |u| ≤ 3)",
        "say": "So many measurements are wrong that even a bounded kernel's one minimum is "
               "dragged; consensus finds the inliers and I refit on them alone.",
    },
}

# noise -> (name suffix, Unicode data term, LaTeX data term, sentence)
_NOISE = {
    "ols": {
        "suffix": "",
        "residual": "(z − Hx)/σ",
        "residual_tex": r"(z_i - h_i^\mathsf{T} x)/\sigma",
        "say": "Every row carries the same σ, so weighting changes nothing.",
    },
    "wls": {
        "suffix": ", weighted by R",
        "residual": "L⁻¹(z − Hx) with R = LLᵀ",
        "residual_tex": r"L^{-1}(z - Hx),\ R = LL^\mathsf{T}",
        "say": "The rows are not equally good, so I whiten by the Cholesky factor of R before "
               "anything else.",
    },
}

# prior -> (name suffix, Unicode prior term, LaTeX prior term, solver note, sentence)
_PRIOR = {
    "none": {
        "suffix": "",
        "term": "",
        "term_tex": "",
        "solver": "",
        "say": "",
    },
    "map": {
        "suffix": " with a prior (MAP)",
        "term": " + ½(x − x₀)ᵀP₀⁻¹(x − x₀)",
        "term_tex": r" + \tfrac12 (x - x_0)^\mathsf{T} P_0^{-1} (x - x_0)",
        "solver": "; the prior enters as extra rows L₀⁻¹(x − x₀), with weight exactly 1",
        "say": "The prior is one more information term, extra rows in the same solve: this is "
               "the Kalman update in information form.",
    },
}


def _data_term(family: str, noise: str) -> tuple[str, str]:
    """The data term of the cost, Unicode and LaTeX."""
    res, res_tex = _NOISE[noise]["residual"], _NOISE[noise]["residual_tex"]
    if family == "ls":
        if noise == "ols":
            return "½‖(z − Hx)/σ‖²", r"\tfrac12 \lVert (z - Hx)/\sigma \rVert^2"
        return "½(z − Hx)ᵀR⁻¹(z − Hx)", r"\tfrac12 (z - Hx)^\mathsf{T} R^{-1} (z - Hx)"
    if family == "consensus":
        # the refit on the inliers is one step of truncated least squares from the
        # consensus fit: a redescending cost, which is why its start matters
        return (f"Σᵢ ½ min(uᵢ², 3²), u = {res}",
                rf"\textstyle\sum_i \tfrac12 \min(u_i^2, 3^2),\ u = {res_tex}")
    # Huber's kernel acts on each whitened residual u_i
    return f"Σᵢ ρ(uᵢ), u = {res}", rf"\textstyle\sum_i \rho(u_i),\ u = {res_tex}"


def _choices(answers: dict) -> tuple[str, str, str]:
    if answers["outliers"] == "no":
        family = "ls"
    else:
        family = "consensus" if answers["heavy"] == "yes" else "robust"
    noise = "wls" if answers["unequal"] == "yes" else "ols"
    prior = "map" if answers["prior"] == "yes" else "none"
    return family, noise, prior


def _asked(answers: dict) -> tuple[str, ...]:
    """The questions the tree asks for these answers, in order."""
    return tuple(q for q in ORDER if q != "heavy" or answers["outliers"] == "yes")


def _check(params: dict | None) -> dict:
    p = merge_params(PARAMS, params)
    for q, a in p.items():
        if a not in ANSWERS:
            raise ValueError(f"{q} must be 'yes' or 'no'; got {a!r}")
    return p


def leaf(family: str, noise: str, prior: str) -> dict:
    """The leaf for three choices: every readout but the path (plain strings).

    Parameters
    ----------
    family : {"ls", "robust", "consensus"}
    noise : {"ols", "wls"}
    prior : {"none", "map"}

    Returns
    -------
    dict
        ``leaf``, ``estimator``, ``cost``, ``cost_tex``, ``solver``, ``lab_call``, ``say``.

    Examples
    --------
    >>> leaf("ls", "wls", "map")["estimator"]
    'least squares, weighted by R with a prior (MAP)'
    """
    f, n, pr = _FAMILY[family], _NOISE[noise], _PRIOR[prior]
    data, data_tex = _data_term(family, noise)
    say = " ".join(s for s in (f["say"], n["say"], pr["say"]) if s)
    return {
        "leaf": f"{family}-{noise}-{prior}",
        "estimator": f["name"] + n["suffix"] + pr["suffix"],
        "cost": data + pr["term"],
        "cost_tex": data_tex + pr["term_tex"],
        "solver": f["solver"] + pr["solver"],
        "lab_call": f["lab_call"],
        "say": say,
    }


def readouts(params: dict | None = None) -> dict:
    """The leaf the four answers reach, and the path to it, as one flat dict of strings.

    Parameters
    ----------
    params : dict, optional
        Any of ``outliers``, ``heavy``, ``unequal``, ``prior`` mapped to
        ``"yes"`` or ``"no"``; the rest take :data:`PARAMS`.

    Returns
    -------
    dict
        The keys :data:`KEYS` (see the module docstring), every value a string.

    Raises
    ------
    ValueError
        For an unknown question or an answer other than ``"yes"``/``"no"``.

    Examples
    --------
    >>> r = readouts({"outliers": "yes", "heavy": "yes"})
    >>> r["leaf"], r["depth"]
    ('consensus-ols-none', '4')
    >>> r["path"]
    'outliers=yes > heavy=yes > unequal=no > prior=no'
    >>> readouts({"heavy": "yes"})["heavy"]     # not asked when nothing is wrong
    'skipped'
    """
    p = _check(params)
    asked = _asked(p)
    out = leaf(*_choices(p))
    out["path"] = " > ".join(f"{q}={p[q]}" for q in asked)
    out["depth"] = str(len(asked))
    out["heavy"] = p["heavy"] if "heavy" in asked else "skipped"
    return {k: out[k] for k in KEYS}


def leaves() -> list[dict]:
    """Every distinct leaf with the answers that reach it, in the tree's left-to-right order.

    The ``outliers = no`` side does not ask ``heavy``; its leaves carry
    ``heavy = "no"`` in ``answers`` (any value reaches them).

    Examples
    --------
    >>> len(leaves())
    12
    """
    out = []
    for o in ANSWERS:
        for h in (ANSWERS if o == "yes" else ("no",)):
            for u in ANSWERS:
                for pr in ANSWERS:
                    answers = {"outliers": o, "heavy": h, "unequal": u, "prior": pr}
                    out.append({"answers": answers, **readouts(answers)})
    return out


def tree() -> dict:
    """The whole tree as nested plain data: a node asks, a leaf answers.

    A node is ``{"question": id, "text": ..., "yes": node_or_leaf, "no": node_or_leaf}``;
    a leaf is ``{"leaf": id, "estimator": ...}`` (the :func:`leaf` record).

    Examples
    --------
    >>> t = tree()
    >>> t["question"], t["no"]["question"], t["yes"]["question"]
    ('outliers', 'unequal', 'heavy')
    """
    def build(answers: dict) -> dict:
        pending = [q for q in _asked({**PARAMS, **answers}) if q not in answers]
        if not pending:
            full = {**PARAMS, **answers}
            return leaf(*_choices(full))
        q = pending[0]
        return {"question": q, "text": QUESTIONS[q],
                **{a: build({**answers, q: a}) for a in ANSWERS}}
    return build({})


# ---------------------------------------------------------------------------
# what a leaf runs, on a line: the lab called as the leaf's lab_call says
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class LineFit:
    """What :func:`fit_line` returns.

    Attributes
    ----------
    theta : ndarray, shape (2,), float64
        Intercept and slope, model units.
    inliers : ndarray, shape (N,), bool
        The rows the final solve used with weight one (every row for least
        squares and Huber; the consensus inliers for the consensus leaf).
    """

    theta: np.ndarray
    inliers: np.ndarray


def fit_line(family: str, x, z, sigma: float) -> LineFit:
    """Run a leaf's estimator family on the line ``z = a + b x`` with noise ``sigma``.

    The rows are whitened first (``H/sigma``, ``z/sigma``), so every kernel
    threshold is a count of standard deviations and the scale is fixed at 1:
    the lab is called exactly as the leaf's ``lab_call`` reads.

    Parameters
    ----------
    family : {"ls", "robust", "consensus"}
    x, z : array_like, shape (N,), float64
        Abscissae and measurements.
    sigma : float
        The measurements' standard deviation (the ``ols`` noise model), > 0.

    Returns
    -------
    LineFit

    Examples
    --------
    Chapter 3's four points (one bad association) with sigma = 0.1: least
    squares is dragged, the consensus refit is exact.

    >>> x, z = [0.0, 1.0, 2.0, 3.0], [1.0, 3.0, 5.0, 0.0]
    >>> fit_line("ls", x, z, 0.1).theta.round(2)
    array([ 2.4, -0.1])
    >>> f = fit_line("consensus", x, z, 0.1)
    >>> f.theta.round(6), f.inliers.tolist()
    (array([1., 2.]), [True, True, True, False])
    """
    if family not in _FAMILY:
        raise ValueError(f"family must be one of {sorted(_FAMILY)}; got {family!r}")
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    Hw, zw = il.line_design(x) / sigma, z / sigma
    every = np.ones(x.size, dtype=bool)
    if family == "ls":
        return LineFit(wls_lab.wls_sqrt(il.line_design(x), z, sigma)[0], every)
    if family == "robust":
        # fixed scale: on whitened rows s = 1, so delta is 1.345 standard deviations.  IRLS
        # converges linearly and can crawl when rows sit near delta (one of the 200 benchmark
        # sets was still 0.01 off after 50 sweeps), hence the generous cap
        return LineFit(il.irls(Hw, zw, "huber", HUBER_DELTA, scale=1.0, iters=HUBER_ITERS).theta,
                       every)
    start = il.lmeds_line(x, z)
    inl = np.abs(zw - Hw @ start) <= INLIER_GATE
    return LineFit(il.weighted_lstsq(Hw, zw, inl.astype(float)), inl)


#: The benchmark's line, noise and wrong line (see the module docstring).
BENCH_THETA = (1.0, 2.0)
BENCH_SIGMA = 0.5
BENCH_WRONG = (12.0, -0.5)


def structured_line(seed: int, N: int = 40, fraction: float = 0.4):
    """One seeded data set: N points on ``1 + 2x`` (sigma 0.5), a fraction moved to ``12 - 0.5x``.

    Returns ``(x, z, wrong)``: (N,) abscissae in [0, 10], (N,) measurements and
    the (k,) indices of the points on the wrong line, ``k = round(fraction N)``.
    Structured outliers -- a second consistent line, like a wrong aisle -- are
    the hard case for a robust kernel: they pull together.
    """
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 10.0, N))
    z = BENCH_THETA[0] + BENCH_THETA[1] * x + BENCH_SIGMA * rng.standard_normal(N)
    k = int(round(fraction * N))
    wrong = rng.choice(N, k, replace=False)
    z[wrong] = BENCH_WRONG[0] + BENCH_WRONG[1] * x[wrong] + BENCH_SIGMA * rng.standard_normal(k)
    return x, z, wrong


@dataclass(frozen=True)
class Benchmark:
    """What :func:`benchmark` returns: mean errors ``|theta_hat - theta|`` and their SEs.

    ``*_err`` and ``*_se`` are in model units (the (a, b) Euclidean norm);
    ``trials`` is the count of data sets.
    """

    trials: int
    fraction: float
    start_err: float
    start_se: float
    huber_err: float
    huber_se: float
    refit_err: float
    refit_se: float


def benchmark(trials: int = 200, fraction: float = 0.4) -> Benchmark:
    """The consensus leaf against Huber over ``trials`` seeded :func:`structured_line` sets."""
    truth = np.array(BENCH_THETA)
    errs = {"start": [], "huber": [], "refit": []}
    for seed in range(trials):
        x, z, _ = structured_line(seed, fraction=fraction)
        errs["start"].append(il.lmeds_line(x, z))
        errs["huber"].append(fit_line("robust", x, z, BENCH_SIGMA).theta)
        errs["refit"].append(fit_line("consensus", x, z, BENCH_SIGMA).theta)
    out = {}
    for k, thetas in errs.items():
        e = np.linalg.norm(np.array(thetas) - truth, axis=1)
        out[f"{k}_err"] = float(e.mean())
        out[f"{k}_se"] = float(e.std(ddof=1) / np.sqrt(trials))
    return Benchmark(trials=trials, fraction=fraction, **out)
