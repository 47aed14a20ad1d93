"""The lab registry: the one place that lists the labs and their settings.

Everything that needs to know which labs exist -- the grader's command line,
runner and sandbox, the self-test, the stub generator, the release -- reads
:data:`LABS` (or :func:`lab`).  ``tests/labs/test_registry.py`` checks that
``pyproject.toml``'s package map and the folders on disk agree with it.

A lab is three folders and a suite:

``labsolutions/<name>/<name>/``  the reference package (installed editable as ``<name>``)
``labs/<name>/<name>/``          the student stub, generated from the reference
``labs/<name>/tests/``           the public checks a student runs with ``pytest labs/<name>``
``grader.suites.<name>``         the hidden suite (``grader/suites/<name>/test_*.py``)

Its grading settings (the inverse penalty, the public checks' points, the
hidden tests' visibility) are read by the grader and nowhere else defined.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from course.paths import ROOT

__all__ = ["Lab", "LABS", "NAMES", "VISIBILITIES", "lab"]

#: Gradescope's visibilities of a results line, from never shown to always shown.
VISIBILITIES: tuple[str, ...] = ("hidden", "after_due_date", "after_published", "visible")


@dataclass(frozen=True)
class Lab:
    """One autograded lab and its grading settings."""

    name: str
    title: str
    #: Imported in the worker (trusted code) before the student's package, for the
    #: submissions whose code names them (``grader.pipeline.named_preimports``): an
    #: import inside a call would cost the call its deadline.  A batch job's warm
    #: sandbox imports all of them once for every worker it forks.
    preimport: tuple[str, ...] = ()
    #: Fraction of the lab's points (hidden tests and public checks together)
    #: taken off, once, by the grader when an explicit inverse is found.
    inverse_penalty: float = 0.15
    #: Points of each public check when it is graded.
    public_points: float = 1.0
    #: Gradescope visibility of the hidden tests (one of :data:`VISIBILITIES`).
    hidden_visibility: str = "after_due_date"
    #: Reference functions -- pure and expensive -- that a grading run computes once per
    #: process for the same arguments (``grader.reference.memoized``).
    memoize: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"a lab's name is its package's: {self.name!r}")
        if not 0.0 <= self.inverse_penalty < 1.0:
            raise ValueError("inverse_penalty is a fraction of the lab's points, in [0, 1)")
        if not self.public_points > 0:
            raise ValueError("public_points must be positive")
        if self.hidden_visibility not in VISIBILITIES:
            raise ValueError(f"hidden_visibility must be one of {VISIBILITIES}")

    @property
    def package_dir(self) -> Path:
        """The reference package, ``labsolutions/<name>/<name>``."""
        return ROOT / "labsolutions" / self.name / self.name

    @property
    def stub_dir(self) -> Path:
        """The student stub package, ``labs/<name>/<name>``."""
        return ROOT / "labs" / self.name / self.name

    @property
    def public_tests_dir(self) -> Path:
        """The public checks, ``labs/<name>/tests``."""
        return ROOT / "labs" / self.name / "tests"

    @property
    def rules_check(self) -> Path:
        """The public no-inverse check (generated from a template by ``course.labs.stubs``).

        A grading run leaves it out: its results line for the rule (the same
        checker, the same findings) charges the inverse penalty once.
        """
        return self.public_tests_dir / f"test_{self.name}_rules.py"

    @property
    def suite(self) -> str:
        """The hidden suite's package, ``grader.suites.<name>``."""
        return f"grader.suites.{self.name}"


LABS: tuple[Lab, ...] = (
    # scipy.stats: the docstrings state the bands and the gate as chi2 quantiles, so most
    # solutions import it, often inside the function; imported in the call it costs seconds
    # of the call's deadline on a busy machine (a right answer timed out), preimported nothing
    Lab("nis_lab", "NIS and whitening", preimport=("scipy.special", "scipy.stats")),
    Lab("wls_lab", "Weighted least squares with a prior, without an inverse",
        preimport=("scipy.linalg",)),
    # scipy.optimize: basin_fold's docstring names fsolve; scipy.stats: mad_sigma's factor is
    # a normal quantile.  Both cost over 10 s of a call's deadline imported in the call on a
    # busy machine without bytecode caches (a right mad_sigma timed out)
    Lab("irls_lab", "Robust kernels, IRLS and masking",
        preimport=("scipy.linalg", "scipy.optimize", "scipy.stats"),
        memoize=("basin_gap",)),
)

NAMES: tuple[str, ...] = tuple(x.name for x in LABS)


def lab(name: str) -> Lab:
    """The registered lab called ``name``; ``ValueError`` names the choices otherwise."""
    for x in LABS:
        if x.name == name:
            return x
    raise ValueError(f"unknown lab {name!r}; choose one of {', '.join(NAMES)}")
