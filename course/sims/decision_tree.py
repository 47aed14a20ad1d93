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

* the *family* -- least squares (no outliers), a robust M-estimator solved by
  IRLS (some outliers), or consensus followed by IRLS (many);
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
"""

from __future__ import annotations

from course.sims.registry import merge_params

ANSWERS = ("yes", "no")
#: Above this contaminated fraction a kernel started from least squares is no
#: longer trusted to find the right basin; find the inliers by consensus first.
HEAVY_FRACTION = "30 %"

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
        "solver": "IRLS: weighted QR solves with w = ψ(u)/u, δ = 1.345 on whitened residuals, "
                  "started from the least-squares fit",
        "lab_call": "irls_lab.irls",
        "say": "A few measurements are wrong, so I bound their pull with Huber's kernel; IRLS "
               "runs it on the WLS solver I already have, and I log the weights to prove it "
               "engaged.",
    },
    "consensus": {
        "name": "consensus, then a robust polish",
        "solver": "RANSAC or LMedS for the start (k = log(1−p)/log(1−wˢ) draws), "
                  "then IRLS from that start",
        "lab_call": "irls_lab.lmeds_line, then irls_lab.irls",
        "say": "So many measurements are wrong that a kernel started from least squares can land "
               "in the wrong basin; consensus finds the inliers, the kernel refines them.",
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
    # a robust kernel acts on each whitened residual u_i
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
