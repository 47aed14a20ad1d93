"""Pre-imports follow the submission: a worker imports the lab's pre-import modules
that the submission's code names, and only those (``grader.pipeline.named_preimports``).

The unit tests read sources by hand; the graded test looks from inside two fresh
sandboxes, through what each package prints when it is imported.
"""

from __future__ import annotations

import pytest
from helpers import FAST, grade_set, make_submission, write_submission

from course.labs import lab
from grader.launch import zygote_possible
from grader.pipeline import Options, grade, named_preimports

NIS = lab("nis_lab").preimport                  # ("scipy.special", "scipy.stats")
IRLS = lab("irls_lab").preimport                # ("scipy.linalg", "scipy.optimize", "scipy.stats")


@pytest.mark.parametrize(("code", "expected"), [
    ("import scipy.stats\n", ("scipy.stats",)),
    ("from scipy import stats as st\n", ("scipy.stats",)),
    ("def f(p):\n    from scipy.stats import chi2\n    return chi2.ppf(p, 2)\n",
     ("scipy.stats",)),
    ("import scipy\n\ndef f(p):\n    return scipy.stats.chi2.ppf(p, 2)\n", ("scipy.stats",)),
    ("def f(p):\n    from scipy.special import chdtri\n    return chdtri(2, 1 - p)\n",
     ("scipy.special",)),
    ("from scipy import special, stats\n", ("scipy.special", "scipy.stats")),
    ("import numpy as np\n\ndef f(y):\n    return float(y @ y)\n", ()),
], ids=["import", "from-as", "inside-a-call", "attribute", "special", "both", "neither"])
def test_a_module_is_pre_imported_when_the_code_names_it(code, expected):
    assert named_preimports(NIS, {"nis_lab/__init__.py": code}) == expected


def test_names_in_strings_docstrings_and_comments_do_not_count():
    code = ('"""Bands are chi2 quantiles, as scipy.stats.chi2.ppf gives them."""\n'
            "# scipy.special would do as well\n"
            "NOTE = 'see scipy.stats'\n")
    assert named_preimports(NIS, {"nis_lab/__init__.py": code}) == ()


def test_every_module_of_the_package_is_read_and_the_lab_order_kept():
    sources = {"irls_lab/__init__.py": "from .fit import irls\n",
               "irls_lab/fit.py": "from scipy import stats\n",
               "irls_lab/instruments.py": "def g():\n    from scipy.optimize import fsolve\n"}
    assert named_preimports(IRLS, sources) == ("scipy.optimize", "scipy.stats")


def test_code_that_cannot_be_tokenised_gets_every_candidate():
    broken = {"nis_lab/__init__.py": "def f(:\n    '''never closed\n"}
    assert named_preimports(NIS, broken) == NIS
    assert named_preimports((), broken) == ()


PROBE = ("import sys as _sys\n"
         "print('PRELOADED', sorted(m for m in ('scipy.special', 'scipy.stats')"
         " if m in _sys.modules))\n")


def test_the_worker_imports_what_the_package_names_and_nothing_more(sandbox, tmp_path):
    """Three fresh sandboxes: the reference (it names scipy.special, never scipy.stats),
    the reference plus a call that imports scipy.stats, and a package naming neither.
    The probe prints without flushing, as students do: what an import prints reaches
    the student even from a package no call ever reaches (the bare one)."""
    plain = make_submission(tmp_path / "plain", appended="\n" + PROBE)
    named = make_submission(tmp_path / "named", appended=(
        "\n\ndef _quantile(p):\n    from scipy.stats import chi2\n    return chi2.ppf(p, 2)\n"
        + PROBE))
    bare = write_submission(tmp_path / "bare", PROBE)
    seen = {}
    for name, sub in (("plain", plain), ("named", named), ("bare", bare)):
        res = grade("nis_lab", sub, tmp_path / f"out-{name}",
                    Options(student_id=name, limits=FAST)).results
        seen[name] = next(ln for ln in res["output"].splitlines() if "PRELOADED" in ln)
    assert seen == {"plain": "PRELOADED ['scipy.special']",
                    "named": "PRELOADED ['scipy.special', 'scipy.stats']",
                    "bare": "PRELOADED []"}


def test_a_batch_jobs_warm_sandbox_has_every_pre_import_loaded(sandbox, tmp_path):
    """A batch job's zygote imports the whole list once, for every worker it forks:
    a package naming neither module finds both loaded."""
    if not zygote_possible():
        pytest.skip("the zygote needs bubblewrap as root")
    bare = write_submission(tmp_path / "subs" / "bare", PROBE)
    graded = grade_set({"bare": bare}, tmp_path / "out", jobs=1, zygote=True)["bare"]
    assert "PRELOADED ['scipy.special', 'scipy.stats']" in graded.results["output"].splitlines()
