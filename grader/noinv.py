"""The static half of the no-inverse rule: read the submission's AST.

Flags, as *violations*: any reference (a call, an alias, an import) to
``numpy.linalg.inv``/``pinv``, ``scipy.linalg.inv``/``pinv``/``pinvh`` under
any import alias or assignment alias; ``.I`` on an ``np.matrix``;
``** -1`` on an ``np.matrix``; ``matrix_power(A, -k)``.  Flags for *review*
(no penalty, a person should look): dynamic attribute access and dynamic code
(``getattr`` with a computed name, ``importlib``, ``__import__``,
``eval``/``exec``/``compile``, ``__dict__``/``vars`` on a module).  Parsing
only -- nothing of the submission runs here.

The same checker judges the public rules check a student runs
(``labs/<lab>/tests/test_<lab>_rules.py``, through :func:`check_package`)
and the hidden rule line of a grading run (through :func:`check_sources`), so
the two always agree.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

BANNED = {"inv", "pinv", "pinvh"}
LIB_ROOTS = ("numpy", "scipy")
MATRIX_MAKERS = {"numpy.matrix", "numpy.asmatrix", "numpy.mat", "numpy.matlib.matrix"}
DYNAMIC_CALLS = {"getattr", "__import__", "eval", "exec", "compile", "vars", "globals",
                 "locals"}


@dataclass
class Finding:
    path: str
    line: int
    what: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.what}"


@dataclass
class NoInvReport:
    violations: list[Finding] = field(default_factory=list)
    review: list[Finding] = field(default_factory=list)
    unparsable: list[str] = field(default_factory=list)


def _banned_name(qual: str | None) -> bool:
    if not qual:
        return False
    parts = qual.split(".")
    return parts[0] in LIB_ROOTS and parts[-1] in BANNED and "linalg" in parts[:-1]


class _Visitor(ast.NodeVisitor):
    def __init__(self, path: str, report: NoInvReport) -> None:
        self.path = path
        self.report = report
        self.alias: dict[str, str] = {}        # local name -> qualified name
        self.matrices: set[str] = set()        # names bound to an np.matrix

    # name resolution ---------------------------------------------------------
    def qual(self, node: ast.AST) -> str | None:
        if isinstance(node, ast.Name):
            return self.alias.get(node.id)
        if isinstance(node, ast.Attribute):
            base = self.qual(node.value)
            return f"{base}.{node.attr}" if base else None
        return None

    def flag(self, node: ast.AST, what: str) -> None:
        self.report.violations.append(Finding(self.path, getattr(node, "lineno", 0), what))

    def review(self, node: ast.AST, what: str) -> None:
        self.report.review.append(Finding(self.path, getattr(node, "lineno", 0), what))

    # imports -----------------------------------------------------------------
    def visit_Import(self, node: ast.Import) -> None:
        for a in node.names:
            if a.asname:
                self.alias[a.asname] = a.name
            else:
                root = a.name.split(".")[0]
                self.alias[root] = root
            if a.name.split(".")[0] in ("importlib",):
                self.review(node, f"imports {a.name} (dynamic imports)")
            if _banned_name(a.name):
                self.flag(node, f"imports {a.name}")
        self.generic_visit(node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        mod = node.module or ""
        if node.level:                        # relative import: the student's own code
            self.generic_visit(node)
            return
        for a in node.names:
            local = a.asname or a.name
            if a.name == "*":
                if mod.split(".")[0] in LIB_ROOTS and "linalg" in mod:
                    self.review(node, f"from {mod} import * (brings inv into scope)")
                    for b in BANNED:
                        self.alias.setdefault(b, f"{mod}.{b}")
                continue
            q = f"{mod}.{a.name}"
            self.alias[local] = q
            if _banned_name(q):
                self.flag(node, f"imports {q}")
            if mod.split(".")[0] == "importlib" or a.name == "import_module":
                self.review(node, f"imports {q} (dynamic imports)")
        self.generic_visit(node)

    # aliases by assignment -----------------------------------------------------
    def visit_Assign(self, node: ast.Assign) -> None:
        q = self.qual(node.value)
        is_matrix = self._is_matrix(node.value)
        for t in node.targets:
            if isinstance(t, ast.Name):
                if q:
                    self.alias[t.id] = q
                if is_matrix:
                    self.matrices.add(t.id)
        self.generic_visit(node)

    def _is_matrix(self, node: ast.AST) -> bool:
        if isinstance(node, ast.Call) and self.qual(node.func) in MATRIX_MAKERS:
            return True
        return isinstance(node, ast.Name) and node.id in self.matrices

    # uses ----------------------------------------------------------------------
    def visit_Attribute(self, node: ast.Attribute) -> None:
        q = self.qual(node)
        if _banned_name(q):
            self.flag(node, f"uses {q}")
        elif node.attr == "I" and self._is_matrix(node.value):
            self.flag(node, "np.matrix(...).I (matrix inverse)")
        elif node.attr == "__dict__" and (self.qual(node.value) or "").split(".")[0] in LIB_ROOTS:
            self.review(node, "reads a library module's __dict__")
        self.generic_visit(node)

    def visit_Name(self, node: ast.Name) -> None:
        if isinstance(node.ctx, ast.Load) and _banned_name(self.alias.get(node.id)):
            self.flag(node, f"uses {self.alias[node.id]} (as {node.id})")
        self.generic_visit(node)

    def visit_BinOp(self, node: ast.BinOp) -> None:
        if isinstance(node.op, ast.Pow) and self._is_matrix(node.left) and _negative(node.right):
            self.flag(node, "np.matrix ** -1 (matrix inverse)")
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        fq = self.qual(node.func)
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fq and fq.endswith("matrix_power") and len(node.args) >= 2 and _negative(node.args[1]):
            self.flag(node, "matrix_power with a negative exponent (an inverse)")
        if fname in DYNAMIC_CALLS or (fq or "").endswith("import_module"):
            target = fname or fq
            if fname == "getattr" and len(node.args) >= 2:
                name = node.args[1]
                if isinstance(name, ast.Constant) and isinstance(name.value, str):
                    base = self.qual(node.args[0])
                    if name.value in BANNED and (base is None or base.split(".")[0] in LIB_ROOTS):
                        self.flag(node, f"getattr(..., {name.value!r})")
                    self.generic_visit(node)
                    return
            if fname not in ("locals", "globals", "vars") or node.args:
                self.review(node, f"dynamic access: {target}(...)")
        self.generic_visit(node)


def _negative(node: ast.AST) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return (isinstance(node.operand, ast.Constant)
                and isinstance(node.operand.value, (int, float)))
    return isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
        and not isinstance(node.value, bool) and node.value < 0


def check_sources(sources: dict[str, str]) -> NoInvReport:
    """Check ``{path: source text}``; every file is parsed, none is run."""
    report = NoInvReport()
    for path, text in sorted(sources.items()):
        try:
            tree = ast.parse(text, filename=path)
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            report.unparsable.append(path)
            continue
        try:
            _Visitor(path, report).visit(tree)
        except RecursionError:
            report.unparsable.append(path)
    return report


def package_sources(package_dir: Path) -> dict[str, str]:
    """``{<package>/<rel path>: text}`` of every ``.py`` file of a package folder."""
    package_dir = Path(package_dir)
    return {f"{package_dir.name}/{p.relative_to(package_dir).as_posix()}":
            p.read_text(errors="replace")
            for p in sorted(package_dir.rglob("*.py")) if "__pycache__" not in p.parts}


def check_package(package_dir: Path) -> NoInvReport:
    """:func:`check_sources` on every ``.py`` file of a package folder."""
    return check_sources(package_sources(package_dir))
