"""The no-inverse rule binds the course's own code.

Solves go through factorisations.  A chapter that calls an explicit inverse
to demonstrate its failure marks the line ``# inv-demo``; anything else that
reaches for inv/pinv/pinvh fails here.
"""

from __future__ import annotations

import ast

import jupytext
import pytest

from course.paths import ROOT

BANNED = {"inv", "pinv", "pinvh"}
PY_ROOTS = ["labsolutions", "course", "drills"]


def _violations(source: str, where: str):
    tree = ast.parse(source)
    lines = source.splitlines()
    found = []
    for node in ast.walk(tree):
        name = None
        if isinstance(node, ast.Attribute) and node.attr in BANNED:
            name = node.attr
        elif isinstance(node, ast.ImportFrom) and node.module and "linalg" in node.module:
            if any(a.name in BANNED for a in node.names):
                name = "import of " + ", ".join(a.name for a in node.names if a.name in BANNED)
        elif isinstance(node, ast.Attribute) and node.attr == "I":
            name = ".I (matrix inverse)"
        if name:
            line = lines[node.lineno - 1]
            if "# inv-demo" not in line:
                found.append(f"{where}:{node.lineno}: {name}: {line.strip()}")
    return found


def _python_files():
    for top in PY_ROOTS:
        yield from sorted((ROOT / top).rglob("*.py"))


def test_rule_checker_catches_the_usual_spellings():
    src = "import numpy as np\nfrom scipy.linalg import pinvh\nx = np.linalg.inv(A) @ b\n"
    assert len(_violations(src, "t")) == 2
    assert not _violations("x = np.linalg.inv(A)  # inv-demo\n", "t")


@pytest.mark.parametrize("path", list(_python_files()), ids=lambda p: str(p.relative_to(ROOT)))
def test_package_code_forms_no_inverse(path):
    assert not _violations(path.read_text(), str(path.relative_to(ROOT)))


@pytest.mark.parametrize("path", sorted((ROOT / "book").rglob("*.md")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_chapter_code_cells_form_no_inverse(path):
    nb = jupytext.read(path)
    bad = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            try:
                bad += _violations(cell.source, f"{path.name} cell {i}")
            except SyntaxError:
                pass  # IPython magics; nothing of ours uses them
    assert not bad, "\n".join(bad)
