"""Every public name of the three labs documents itself in NumPy style, checked by numpydoc.

The docstring is the student's specification (the stub keeps it and nothing
else), so a missing section is a missing piece of the spec.  Functions go
through ``numpydoc.validate`` with every check on except:

* ``SA01`` (a See Also section): each lab's module docstring is its table of
  contents; repeating it in every function would be noise.

Functions also need a Raises section (unless they take nothing that could be
wrong), parameters that state shapes or dtypes, and a worked example (which
``tests/test_doctests.py`` runs).  Result records are frozen dataclasses
whose Attributes section names every field.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect

import pytest
from numpydoc.docscrape import ClassDoc
from numpydoc.validate import validate

from course.labs.stubs import LABS

IGNORED = {"SA01"}
NOTHING_TO_RAISE = {("irls_lab", "bench_points"), ("irls_lab", "four_points")}


def _public(kind):
    for lab in LABS:
        module = importlib.import_module(lab)
        for name in module.__all__:
            obj = getattr(module, name)
            if kind(obj):
                yield lab, name, obj


FUNCTIONS = list(_public(inspect.isfunction))
RECORDS = list(_public(lambda obj: inspect.isclass(obj) and dataclasses.is_dataclass(obj)))


def _ids(v):
    return v if isinstance(v, str) else ""


@pytest.mark.parametrize("lab, name, func", FUNCTIONS, ids=_ids)
def test_numpydoc_validation(lab, name, func):
    """numpydoc.validate finds nothing wrong but the ignored checks."""
    errors = [f"{code}: {msg}" for code, msg in validate(f"{lab}.{name}")["errors"]
              if code not in IGNORED]
    assert not errors, f"{lab}.{name}:\n" + "\n".join(errors)


@pytest.mark.parametrize("lab, name, func", FUNCTIONS, ids=_ids)
def test_the_spec_sections_a_student_needs(lab, name, func):
    """Parameters stating shapes or dtypes, a Raises section and a worked example."""
    doc = inspect.getdoc(func) or ""
    if (lab, name) not in NOTHING_TO_RAISE:
        assert "Raises\n------" in doc, f"{lab}.{name} lacks a Raises section"
    assert ">>> " in doc, f"{lab}.{name} has no worked example"
    if inspect.signature(func).parameters:
        params = doc.split("Parameters\n----------", 1)[1].split("\n\n")[0]
        assert "shape" in params or "float" in params or "int" in params or "str" in params, (
            f"{lab}.{name}: parameters should state shapes and dtypes")


@pytest.mark.parametrize("lab, name, cls", RECORDS, ids=_ids)
def test_records_are_frozen_and_document_every_field(lab, name, cls):
    """Each result record is a frozen dataclass whose Attributes section names each field once."""
    assert cls.__dataclass_params__.frozen, f"{lab}.{name} is not frozen"
    documented = [n for item in ClassDoc(cls)["Attributes"]
                  for n in item.name.replace(" ", "").split(",")]
    fields = [f.name for f in dataclasses.fields(cls)]
    assert sorted(documented) == sorted(fields), f"{lab}.{name}: {documented} vs {fields}"


def test_every_public_function_has_type_hints():
    """Every parameter and the return of every public lab function is annotated."""
    missing = [f"{lab}.{name}({p})" for lab, name, func in FUNCTIONS
               for p, par in inspect.signature(func).parameters.items()
               if par.annotation is inspect.Parameter.empty]
    missing += [f"{lab}.{name} -> ?" for lab, name, func in FUNCTIONS
                if inspect.signature(func).return_annotation is inspect.Signature.empty]
    assert not missing, missing
