"""The figures registry: names say where a builder lives, and a lookup imports only that module."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from course.book import figures
from course.book.build import TIMES, notebook_pages
from course.paths import ROOT


def test_a_figure_is_named_for_its_module():
    def builder():
        return None

    builder.__module__ = "course.figs.ch0"
    with pytest.raises(ValueError, match="must be named 'ch0-"):
        figures.register("ch1-misplaced")(builder)
    assert "ch1-misplaced" not in figures.REGISTRY


def test_every_registered_name_follows_the_rule():
    for name, fn in figures.load_all().items():
        assert name.startswith(fn.__module__.rsplit(".", 1)[-1] + "-"), name


def test_an_unknown_figure_is_refused_with_the_known_names():
    with pytest.raises(KeyError, match="ch0-meter"):
        figures.builder("ch9-nothing")


def test_looking_up_a_figure_imports_only_its_chapter():
    code = ("import sys; from course.book import figures; figures.builder('ch0-meter'); "
            "print(sorted(m for m in sys.modules if m.startswith('course.figs.')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         check=True, env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}).stdout
    assert out.strip() == "['course.figs.ch0']"


@pytest.mark.book
def test_the_build_recorded_each_notebook_execution_time():
    times = json.loads(TIMES.read_text())
    pages = {str(p.relative_to(ROOT)) for p in notebook_pages()}
    assert pages <= set(times), f"pages without an execution time: {sorted(pages - set(times))}"
    assert all(t > 0 for t in times.values())
