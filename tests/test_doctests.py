"""The worked examples in the reference packages' docstrings run and hold."""

import doctest
import importlib
import pkgutil

import pytest

MODULES = ["nis_lab", "wls_lab", "irls_lab"]


def _modules(name):
    """The module and, for a package, every submodule (doctest does not recurse)."""
    module = importlib.import_module(name)
    yield module
    for info in pkgutil.iter_modules(getattr(module, "__path__", [])):
        yield importlib.import_module(f"{name}.{info.name}")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    attempted = failed = 0
    for module in _modules(name):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        attempted += result.attempted
        failed += result.failed
    assert attempted > 0, f"{name} has no docstring examples"
    assert failed == 0
