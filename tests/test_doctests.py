"""The worked examples in the reference packages' docstrings run and hold."""

import doctest
import importlib

import pytest

MODULES = ["nis_lab", "wls_lab"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no docstring examples"
    assert result.failed == 0
