"""Structure of the chapter notebooks: diffable headers, a ledger, no stray outputs."""

from __future__ import annotations

import ast
import re

import jupytext
import pytest

from course.paths import ROOT

NOTEBOOKS = [p for p in sorted((ROOT / "book").rglob("*.md"))
             if p.read_text().startswith("---\njupytext:")]
def code_cells(path):
    """(index, cell) of every code cell of the notebook page at ``path``."""
    return [(i, c) for i, c in enumerate(jupytext.read(path).cells) if c.cell_type == "code"]


PLUMBING = {"rec", "led.record", "glue_figure", "glue_md", "led.at", "led.publish"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_header_is_diffable(path):
    """No volatile jupytext fields; a kernelspec; MyST format."""
    head = path.read_text().split("\n---\n", 1)[0]
    assert "jupytext_version:" not in head
    assert "notebook_metadata_filter" in head
    nb = jupytext.read(path)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    assert nb.metadata["jupytext"]["text_representation"]["format_name"] == "myst"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_plumbing_cells_show_no_output(path):
    """A visible cell must not end with a bare ledger/figure call (its value would print)."""
    bad = []
    for i, cell in code_cells(path):
        tags = cell.metadata.get("tags", [])
        if "remove-cell" in tags or "remove-output" in tags:
            continue
        body = ast.parse(cell.source).body
        if not body:
            continue
        last = body[-1]
        if (isinstance(last, ast.Expr) and isinstance(last.value, ast.Call)
                and ast.unparse(last.value.func) in PLUMBING
                and not cell.source.rstrip().endswith(";")):
            bad.append(i)
    assert not bad, f"{path.name}: cells {bad} would display a plumbing call's return value"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_a_ledgered_notebook_publishes_its_ledger(path):
    src = path.read_text()
    if "Ledger(" in src:
        last_code = [c for c in jupytext.read(path).cells if c.cell_type == "code"][-1]
        assert "publish()" in last_code.source, \
            f"{path.name}: the last cell must publish the ledger"


BOOKKEEPING = re.compile(r"\b(led\.(record|claim|at|publish)|rec\(|glue_md\(|glue_figure\(|glue\()")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_bookkeeping_cells_are_removed_from_the_page(path):
    """Only teaching code is shown: a cell that records, glues or publishes is removed."""
    shown = [i for i, cell in code_cells(path) if BOOKKEEPING.search(cell.source)
             and "remove-cell" not in cell.metadata.get("tags", [])]
    assert not shown, f"{path.name}: bookkeeping cells {shown} are not tagged remove-cell"


LATEX_MARKUP = re.compile(r"\\\\?begin\{[bp]?matrix\}|\\\\?frac")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_chapters_build_latex_with_the_shared_helpers(path):
    """No chapter defines its own LaTeX formatter: course.book.mdmath is the one set."""
    local = []
    for i, cell in code_cells(path):
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            body = None
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Lambda):
                body = node.value
            elif isinstance(node, ast.FunctionDef):
                body = node
            if body is not None and LATEX_MARKUP.search(ast.unparse(body)):
                local.append(f"cell {i}: {ast.unparse(node).splitlines()[0][:60]}")
    assert not local, f"{path.name} defines LaTeX helpers locally: {local}"
