"""The lab registry (course.labs) agrees with pyproject.toml, the folders on disk and the
grader's command line."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from course.labs import LABS, NAMES, VISIBILITIES, Lab, lab
from course.paths import ROOT


def _setuptools():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_pyproject_package_map_matches_registry():
    cfg = _setuptools()
    mapped = {k: v for k, v in cfg["package-dir"].items() if k}
    assert set(mapped) == set(NAMES), "package-dir maps other labs than the registry lists"
    for x in LABS:
        assert (ROOT / mapped[x.name]).resolve() == x.package_dir
        assert x.name in cfg["packages"]
        assert x.suite in cfg["packages"]


@pytest.mark.parametrize("x", LABS, ids=NAMES)
def test_each_lab_has_its_folders(x):
    assert (x.package_dir / "__init__.py").is_file()
    assert (x.stub_dir / "__init__.py").is_file()
    assert x.public_tests_dir.is_dir()
    assert (ROOT / "grader" / "suites" / x.name / "__init__.py").is_file()
    assert 0.0 < x.inverse_penalty < 1.0


def test_unknown_lab_names_the_choices():
    with pytest.raises(ValueError, match="nis_lab, wls_lab, irls_lab"):
        lab("kalman_lab")


def test_every_package_on_disk_is_installed():
    """Every folder with an __init__.py under course/, drills/ and grader/ is in `packages`
    (a subpackage left out, e.g. grader.sandbox, would be missing from a non-editable install)."""
    listed = set(_setuptools()["packages"])
    for top in ("course", "drills", "grader"):
        for init in sorted((ROOT / top).rglob("__init__.py")):
            name = ".".join(init.parent.relative_to(ROOT).parts)
            assert name in listed, f"{name} is not in pyproject's packages"


def test_package_data_ships_the_files_read_at_run_time():
    """trusted.ini (the grading run's pytest config) and the stub generator's templates."""
    data = _setuptools()["package-data"]
    assert "trusted.ini" in data["grader"] and (ROOT / "grader" / "trusted.ini").is_file()
    templates = sorted((ROOT / "course" / "labs" / "templates").glob("*.tmpl"))
    assert len(templates) == 3 and "templates/*.tmpl" in data["course.labs"]


def test_grader_command_line_offers_the_registered_labs(capsys):
    """`python -m grader` takes its --lab choices from the registry, and only those."""
    from grader.__main__ import parser

    for name in NAMES:
        assert parser().parse_args(["selftest", "--lab", name]).lab == [name]
        assert parser().parse_args(["batch", "--lab", name, "subs", "--out", "o"]).lab == name
    with pytest.raises(SystemExit):
        parser().parse_args(["grade", "--lab", "kalman_lab", "--submission", "s", "--out", "o"])
    err = capsys.readouterr().err
    assert "kalman_lab" in err and all(name in err for name in NAMES)


@pytest.mark.parametrize("bad", [dict(inverse_penalty=1.5), dict(inverse_penalty=-0.1),
                                 dict(public_points=0.0), dict(hidden_visibility="sometimes"),
                                 dict(name="not a name")])
def test_a_malformed_lab_is_refused(bad):
    """The penalty is a fraction, the public points positive, the visibility Gradescope's."""
    fields = dict(name="toy_lab", title="Toy")
    fields.update(bad)
    with pytest.raises(ValueError):
        Lab(**fields)


def test_settings_are_the_documented_ones():
    """15 % of a lab's points for an inverse; hidden tests shown after the due date."""
    assert {x.inverse_penalty for x in LABS} == {0.15}
    assert {x.hidden_visibility for x in LABS} == {"after_due_date"} <= set(VISIBILITIES)
    assert all(dataclasses.is_dataclass(x) for x in LABS)


@pytest.mark.parametrize("x", LABS, ids=NAMES)
def test_rules_check_is_the_generated_one(x):
    """The file the grader leaves out of a graded run is the one the generator writes."""
    from course.labs.stubs import LAB_FILES

    rel = x.rules_check.relative_to(ROOT / "labs" / x.name).as_posix()
    assert rel in {k.format(lab=x.name) for k in LAB_FILES} and x.rules_check.is_file()


@pytest.mark.parametrize("x", LABS, ids=NAMES)
def test_memoized_names_are_reference_functions(x):
    """What the grader memoizes exists in the reference, as a function."""
    import importlib

    ref = importlib.import_module(x.name)
    for name in x.memoize:
        assert callable(getattr(ref, name, None)), name
