"""The lab's rules, checked on the source of the functions you have written.

No explicit inverse: solves go through a Cholesky factor or a QR
factorisation.  numpy.linalg.inv/pinv and scipy.linalg.inv/pinv/pinvh are
banned in every function you write (the helpers you were given obey the same
rule).  Functions still holding their `raise NotImplementedError` stub are
not judged yet; until you have written one of yours the check is skipped.
"""

import ast
from pathlib import Path

import pytest

import irls_lab

BANNED = {"inv": "an explicit inverse", "pinv": "a pseudo-inverse", "pinvh": "a pseudo-inverse"}
BANNED_CALLS = {}      # never building a dense diag(w) is checked by the hidden suite

# The functions this lab asks you to write (their bodies are solution regions
# in the reference; the course checks that this list matches).
YOURS = {
    "_weighted_solve",
    "_weighted_solve_batch",
    "_window_means",
    "basin_boundary",
    "basin_fold",
    "basin_gap",
    "cauchy_psi",
    "cauchy_rho",
    "cauchy_weight",
    "frozen_offset",
    "huber_psi",
    "huber_rho",
    "huber_weight",
    "irls",
    "irls_batch",
    "lmeds_line",
    "mad_sigma",
    "robust_cost",
    "shares",
    "two_point_line",
    "weight_health",
    "weight_monitor",
    "weighted_lstsq",
}


def _is_stub(func):
    body = func.body[1:] if ast.get_docstring(func) is not None else func.body
    return (len(body) == 1 and isinstance(body[0], ast.Raise) and body[0].exc is not None
            and "NotImplementedError" in ast.unparse(body[0].exc))


def _written_functions():
    for path in sorted(Path(irls_lab.__file__).resolve().parent.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _is_stub(node):
                yield path.name, node


def _offences(func):
    for node in ast.walk(func):
        name = None
        if isinstance(node, ast.Attribute):
            name = node.attr
        elif isinstance(node, ast.Name):
            name = node.id
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if alias.name in BANNED:
                    yield node.lineno, alias.name, BANNED[alias.name]
            continue
        if name in BANNED:
            yield node.lineno, name, BANNED[name]
        elif name in BANNED_CALLS:
            yield node.lineno, name, BANNED_CALLS[name]


def test_no_inverse_in_your_code():
    """No function you have written forms an explicit or pseudo-inverse."""
    written = list(_written_functions())
    if not any(func.name in YOURS for _, func in written):
        pytest.skip("none of your functions is written yet: nothing to judge")
    found = [f"{fname}:{line}: {func.name} uses {name} ({why})"
             for fname, func in written for line, name, why in _offences(func)]
    assert not found, ("solve through a factorisation (cholesky + solve_triangular, or QR); "
                       "offending lines:\n" + "\n".join(found))
