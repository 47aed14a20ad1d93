"""The student stubs: generated from the solutions, current, importable, free of solution text."""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from course.labs import stubs
from course.paths import ROOT

LABS = stubs.LABS


def _solution_files(lab):
    src = ROOT / "labsolutions" / lab / lab
    return {p.relative_to(src).as_posix(): p for p in sorted(src.rglob("*.py"))
            if "__pycache__" not in p.parts}


@pytest.mark.parametrize("lab", LABS)
def test_committed_stubs_are_up_to_date(lab):
    """labs/<lab>/<lab>/ is exactly what `python -m course.labs.stubs` makes of the solutions."""
    problems = stubs.stale(lab)
    assert not problems, "run `make stubs` and commit labs/:\n" + "\n".join(problems)


def _solution_lines(lab):
    """Stripped lines inside solution regions that never occur outside one (in any of its files)."""
    inside, outside = set(), set()
    for path in _solution_files(lab).values():
        lines = path.read_text().splitlines()
        regions = stubs.solution_regions(path.read_text(), str(path))
        covered = set()
        for begin, end, _, _ in regions:
            covered.update(range(begin + 1, end))
        for i, line in enumerate(lines):
            text = line.strip()
            if text and not text.startswith("###"):
                (inside if i in covered else outside).add(text)
    return inside - outside


@pytest.mark.parametrize("lab", LABS)
def test_no_line_of_a_solution_region_survives(lab):
    """No line that only a solution region contains appears anywhere in the stub package."""
    secret = _solution_lines(lab)
    assert len(secret) > 10, "the lab should have solution regions to hide"
    dst = ROOT / "labs" / lab / lab
    leaked = [f"{p.name}: {line.strip()}" for p in sorted(dst.rglob("*.py"))
              for line in p.read_text().splitlines() if line.strip() in secret]
    assert not leaked, "solution text in the stubs:\n" + "\n".join(leaked)
    for p in dst.rglob("*.py"):
        assert stubs.BEGIN not in p.read_text() and stubs.END not in p.read_text()


@pytest.mark.parametrize("lab", LABS)
def test_docstrings_and_imports_are_kept(lab):
    """Every function keeps its full docstring, and the module-level imports are the solution's."""
    for rel, path in _solution_files(lab).items():
        ref = ast.parse(path.read_text())
        stub = ast.parse((ROOT / "labs" / lab / lab / rel).read_text())
        assert ast.get_docstring(stub) == ast.get_docstring(ref), rel

        def docs(tree):
            return {n.name: ast.get_docstring(n) for n in ast.walk(tree)
                    if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}

        stub_docs = docs(stub)
        for name, doc in docs(ref).items():
            if name in stub_docs:                 # nested helpers live inside regions
                assert stub_docs[name] == doc, f"{rel}:{name} lost its docstring"

        def imports(tree):
            return [ast.unparse(n) for n in tree.body
                    if isinstance(n, (ast.Import, ast.ImportFrom))]

        assert imports(stub) == imports(ref), rel


_PROBE = textwrap.dedent("""
    import importlib, inspect, json, sys
    lab = sys.argv[1]
    sys.path.insert(0, sys.argv[2])
    mod = importlib.import_module(lab)
    sig = {}
    for name in mod.__all__:
        obj = getattr(mod, name)
        sig[name] = str(inspect.signature(obj)) if callable(obj) else repr(type(obj))
    print(json.dumps({"file": mod.__file__, "signatures": sig}))
""")


@pytest.mark.parametrize("lab", LABS)
def test_stub_imports_cleanly_with_the_reference_api(lab):
    """In a fresh interpreter the stub package imports, and exposes the reference's public names
    with identical signatures."""
    proc = subprocess.run([sys.executable, "-c", _PROBE, lab, str(ROOT / "labs" / lab)],
                          capture_output=True, text=True, cwd=ROOT / "labs", timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert Path(out["file"]).resolve().is_relative_to(ROOT / "labs" / lab / lab)
    ref = importlib.import_module(lab)
    want = {name: (str(inspect.signature(getattr(ref, name))) if callable(getattr(ref, name))
                   else repr(type(getattr(ref, name)))) for name in ref.__all__}
    assert out["signatures"] == want


@pytest.mark.parametrize("lab", LABS)
def test_rules_check_lists_the_functions_the_student_writes(lab):
    """The public no-inverse check judges exactly the functions that have solution regions."""
    regions = {r[3] for p in _solution_files(lab).values()
               for r in stubs.solution_regions(p.read_text())}
    tree = ast.parse((ROOT / "labs" / lab / "tests" / f"test_{lab}_rules.py").read_text())
    yours = next(ast.literal_eval(n.value) for n in tree.body
                 if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", None) == "YOURS")
    assert yours == regions


# --------------------------------------------------------------------------
# the generator itself, on small sources
# --------------------------------------------------------------------------

SOURCE = '''\
import numpy as np


def given(x):
    """Kept as written."""
    return x + 1


def task(x):
    """Square it.

    >>> task(3)
    9
    """
    ### BEGIN SOLUTION
    y = np.square(x)
    return y
    ### END SOLUTION


class Box:
    def method(self):
        """Also a task."""
        if True:
            ### BEGIN SOLUTION
            return 42
            ### END SOLUTION
'''


def test_generator_replaces_regions_and_keeps_the_rest():
    """A region becomes one raise at the marker's indentation; everything else is verbatim."""
    out = stubs.stub_source(SOURCE, "t.py")
    assert "np.square" not in out and "return 42" not in out and "### BEGIN" not in out
    assert 'raise NotImplementedError("task is not written yet' in out
    assert re.search(r'^            raise NotImplementedError\("Box\.method is not', out, re.M)
    assert "def given(x):\n    \"\"\"Kept as written.\"\"\"\n    return x + 1" in out
    namespace = {}
    exec(compile(out, "t.py", "exec"), namespace)
    assert namespace["given"](1) == 2
    with pytest.raises(NotImplementedError, match="task"):
        namespace["task"](3)
    assert namespace["task"].__doc__.startswith("Square it.")


@pytest.mark.parametrize("broken, message", [
    ("def f():\n    ### BEGIN SOLUTION\n    return 1\n", "never closed"),
    ("def f():\n    return 1\n    ### END SOLUTION\n", "without"),
    ("### BEGIN SOLUTION\nx = 1\n### END SOLUTION\n", "inside a function"),
    ("def f():\n    ### BEGIN SOLUTION\n    return 1\n        ### END SOLUTION\n", "indented"),
    ("def f():\n    ### BEGIN SOLUTION\n    ### BEGIN SOLUTION\n    return 1\n"
     "    ### END SOLUTION\n", "inside another"),
])
def test_generator_refuses_broken_markers(broken, message):
    """Unmatched, nested, misindented or module-level markers are errors, not silent stubs."""
    with pytest.raises(stubs.StubError, match=message):
        stubs.stub_source(broken, "t.py")


def test_check_mode_reports_a_stale_tree(tmp_path):
    """`write` then `stale` on a scratch copy: clean after writing, dirty after a hand edit or an
    extra file."""
    src = tmp_path / "labsolutions" / "toy_lab" / "toy_lab"
    src.mkdir(parents=True)
    (src / "__init__.py").write_text(SOURCE)
    assert stubs.stale("toy_lab", tmp_path) == ["missing: labs/toy_lab/toy_lab/__init__.py"]
    stubs.write("toy_lab", tmp_path)
    assert stubs.stale("toy_lab", tmp_path) == []
    dst = tmp_path / "labs" / "toy_lab" / "toy_lab"
    (dst / "__init__.py").write_text((dst / "__init__.py").read_text() + "# edited\n")
    (dst / "extra.py").write_text("")
    assert sorted(stubs.stale("toy_lab", tmp_path)) == [
        "not generated (stale file): labs/toy_lab/toy_lab/extra.py",
        "out of date: labs/toy_lab/toy_lab/__init__.py"]
    stubs.write("toy_lab", tmp_path)
    assert stubs.stale("toy_lab", tmp_path) == [] and not (dst / "extra.py").exists()
