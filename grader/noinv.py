"""The static half of the no-inverse rule: read the submission's AST.

Flags, as *violations* (they cost the inverse penalty): any reference (a call,
an alias, an import, a dotted string such as ``attrgetter("linalg.inv")``) to
``inv``/``pinv``/``pinvh``/``tensorinv`` of ``numpy.linalg`` or
``scipy.linalg`` or a private module under them; ``.I`` or ``** -1`` on an
``np.matrix``; ``matrix_power(A, -k)``; LAPACK's inverse routines
(``getri``, ``potri``, ``trtri``, ... by attribute, import or name string, as
``get_lapack_funcs`` takes them); an inverse assembled from a factorisation
(``V @ diag(1/w) @ V.T`` from ``eigh``, ``eig`` or ``svd``: a matrix product
of the factors alone with a reciprocal in it); and a solve (``solve``,
``lstsq``, ``solve_triangular``, ``cho_solve``, ``lu_solve``) whose
right-hand side is ``eye(n)``/``identity(n)`` -- unless the solve sits in a
function whose documented output is a covariance
(:data:`COVARIANCE_OUTPUTS`) or in a helper only those
call (by name, across the submission's files), where that inverse is the answer --
as the covariance, not as a factor: inside those functions too, a solve against the
identity (other than ``solve_triangular``'s whitening operator) multiplied into another
matrix, such as a gain ``(H P)^T @ solve(S, I)``, is a violation.

Flags for *review* (no penalty by itself; an instructor looks): dynamic
attribute access and dynamic code (``getattr`` with a computed name,
``operator.attrgetter`` of a computed name, ``importlib``, ``__import__``,
``eval``/``exec``/``compile``, ``__dict__``/``vars`` on a module); private
linalg modules (``_umath_linalg``, ``_flapack``, ...); and every route to the
grader's own machinery inside the sandbox -- ``sys.modules``, frames,
closures and code objects (``__closure__``, ``cell_contents``,
``__wrapped__``, ``__globals__``, ``f_back``, ...), ``gc``, ``ctypes`` and
imports of ``grader``.  Parsing only -- nothing of the submission runs here;
the run-time half is the worker's spy (:mod:`grader.sandbox.spy`).

The checker fails closed.  A file is read as CPython reads it (the bytes, their
encoding found by :func:`tokenize.detect_encoding`), so what is checked is what
runs; a file that declares any encoding but UTF-8 (``# coding: utf-7`` or
``unicode_escape`` can hide whole lines from a UTF-8 reader), that cannot be
decoded, or that the checker cannot parse or walk, is a *violation* and a review
flag, never a silent "no penalty".  The walk over the syntax tree runs on its
own thread with room for deep nesting, so an expression CPython compiles (a
600-term sum) is checked rather than given up on.

The same checker judges the public rules check a student runs
(``labs/<lab>/tests/test_<lab>_rules.py``, through :func:`check_package`)
and the hidden rule line of a grading run (through :func:`check_sources`), so
the two always agree.
"""

from __future__ import annotations

import ast
import codecs
import io
import re
import sys
import threading
import tokenize
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

#: functions of the labs whose documented return is a covariance (``wls``'s and
#: ``wls_sqrt``'s ``P_hat``, ``kalman_update``'s ``P_post``): inside them -- and in the
#: helpers only they call -- a solve against the identity computes the output itself.
#: This file is shipped alone with the public rules check and the sandbox sees only
#: grader/sandbox, so the worker's spy keeps a copy (a test keeps the two equal).
COVARIANCE_OUTPUTS = frozenset({"wls", "wls_sqrt", "kalman_update"})

BANNED = {"inv", "pinv", "pinvh", "tensorinv"}
#: LAPACK's inverse routines, with or without their type prefix
LAPACK_INVERSE = re.compile(r"^[sdcz]?(getri|potri|trtri|sytri|hetri|pptri|pftri|tftri|tptri)$")
#: private modules under numpy.linalg / scipy.linalg that hold raw inverse routines
PRIVATE_LINALG = ("_umath_linalg", "_flapack", "_clapack", "_batched_linalg", "cython_lapack",
                  "_linalg")
SOLVES = {"solve", "lstsq", "solve_triangular", "cho_solve", "lu_solve"}
IDENTITY_MAKERS = {"eye", "identity"}
FACTORISATIONS = {"eigh", "eig", "svd"}
#: attributes that reach into functions, frames and closures (the spy's wrappers)
INTROSPECTION = {"__closure__", "cell_contents", "__wrapped__", "__code__", "__globals__",
                 "__builtins__", "__kwdefaults__", "__defaults__", "f_back", "f_locals",
                 "f_globals", "gi_frame", "tb_frame", "__self__"}
#: modules whose import is a route to the grader's machinery
MACHINERY = {"gc", "ctypes", "cffi", "grader", "sandbox", "_ctypes"}
SYS_MACHINERY = {"modules", "_getframe", "meta_path", "settrace", "setprofile", "path_hooks"}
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


#: the encodings a source file may declare: CPython's default, with or without a BOM
ALLOWED_ENCODINGS = ("utf-8", "utf-8-sig")
#: what is said, in the results, about a file the checker cannot read (the penalty is
#: the inverse penalty: a file nobody can check could hold anything)
UNREADABLE = ("the no-inverse check cannot read this file ({why}); a file it cannot "
              "check counts as an inverse")
#: Python frames the tree walk may use: about three per level of nesting.  CPython's
#: own parser stops near 3,000 levels under the default recursion limit
#: (``RecursionError ... during ast construction``), which this covers with room.
WALK_FRAMES = 60_000
#: the walk's thread stack: the deepest tree CPython parses walks in 8 MiB (measured on
#: a 2,900-term sum); eight times that for room
WALK_STACK_BYTES = 64 << 20


class SourceText(str):
    """A source file's text as CPython decodes it, carrying the bytes it came from.

    ``raw`` is the file's bytes (what a digest of the submission hashes); ``problem``
    is ``""`` or why the checker will not accept the file (a declared encoding other
    than UTF-8, bytes that do not decode).  A ``str`` everywhere else.
    """

    raw: bytes
    problem: str

    def __new__(cls, text: str, raw: bytes, problem: str = "") -> SourceText:
        self = super().__new__(cls, text)
        self.raw = raw
        self.problem = problem
        return self

    def __reduce__(self):
        return (SourceText, (str(self), self.raw, self.problem))


def _encoding_problem(encoding: str) -> str:
    try:                                     # "UTF8", "utf_8" are UTF-8 too
        name = codecs.lookup(encoding).name
    except LookupError:
        name = encoding
    if name in ALLOWED_ENCODINGS:
        return ""
    return f"it declares the source encoding {encoding!r}; only UTF-8 is allowed"


def read_source(data: bytes) -> SourceText:
    """The text CPython would compile from the bytes ``data`` of a ``.py`` file.

    The encoding is found as CPython finds it (a BOM, a coding cookie on line 1 or 2,
    else UTF-8).  A declared encoding other than UTF-8 is decoded as declared (what
    CPython would run) and marked as a problem; bytes that cannot be decoded at all
    are read as UTF-8 with replacement and marked.
    """
    try:
        encoding, _ = tokenize.detect_encoding(io.BytesIO(data).readline)
    except SyntaxError as exc:                  # an unknown codec, a BOM that contradicts
        return SourceText(data.decode("utf-8", "replace"), data,
                          f"its encoding cannot be read ({exc.msg})")
    try:
        text = data.decode(encoding)
    except (UnicodeDecodeError, LookupError, ValueError) as exc:
        return SourceText(data.decode("utf-8", "replace"), data,
                          f"it is not valid {encoding} ({type(exc).__name__})")
    return SourceText(text, data, _encoding_problem(encoding))


def _text_problem(text: str) -> str:
    """A problem with text handed in as ``str``: a SourceText says; a plain string may
    still carry a coding cookie, which CPython would obey when the file is imported."""
    if isinstance(text, SourceText):
        return text.problem
    try:
        head = "\n".join(text.splitlines()[:2]) + "\n"
        encoding, _ = tokenize.detect_encoding(
            io.BytesIO(head.encode("utf-8", "surrogatepass")).readline)
    except (SyntaxError, UnicodeError) as exc:
        return f"its encoding cannot be read ({type(exc).__name__})"
    return _encoding_problem(encoding)


@dataclass
class _Pending:
    """An identity right-hand side, judged once every file's call graph is known."""

    finding: Finding
    function: str | None                   # the enclosing function, None at module level


@dataclass
class _Graph:
    """Calls between the submission's functions, by name, across all its files."""

    calls: dict[str | None, set[str]] = field(default_factory=dict)
    pending: list[_Pending] = field(default_factory=list)

    def charged(self, allowed: frozenset[str]) -> set[str | None]:
        """Where an identity right-hand side is an inverse: module level, every public
        function outside ``allowed`` that something other than ``allowed`` may call, and
        whatever those call, not passing through ``allowed`` (a helper only covariance
        outputs call is theirs, whether its name is private or public)."""
        callers: dict[str, set[str | None]] = {}
        for f, callees in self.calls.items():
            for callee in callees:
                callers.setdefault(callee, set()).add(f)

        def root(f: str | None) -> bool:
            if f is None or f.startswith("_") or f in allowed:
                return f is None
            # called by nothing here (an entry point: the lab's API, or dead code), or by
            # something outside allowed (then reached below anyway)
            return not callers.get(f) or not callers[f] <= allowed

        roots = {f for f in {None, *self.calls, *(p.function for p in self.pending)} if root(f)}
        seen, todo = set(roots), list(roots)
        while todo:
            for callee in self.calls.get(todo.pop(), ()):
                if callee not in seen and callee not in allowed:
                    seen.add(callee)
                    todo.append(callee)
        return seen


def _lib(qual: str | None) -> list[str]:
    """The parts of a qualified name under numpy/scipy, else []."""
    parts = (qual or "").split(".")
    return parts if parts[0] in LIB_ROOTS else []


def _banned_name(qual: str | None) -> bool:
    parts = _lib(qual)
    return bool(parts) and parts[-1] in BANNED and any("linalg" in p for p in parts[:-1])


def _lapack_name(qual: str | None) -> bool:
    parts = _lib(qual)
    return len(parts) > 1 and bool(LAPACK_INVERSE.match(parts[-1]))


def _private_module(qual: str | None) -> str | None:
    parts = _lib(qual)
    hit = [p for p in parts if p in PRIVATE_LINALG]
    return ".".join(parts[:parts.index(hit[0]) + 1]) if hit else None


DOTTED = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


class _Visitor(ast.NodeVisitor):
    def __init__(self, path: str, report: NoInvReport, graph: _Graph | None = None) -> None:
        self.path = path
        self.report = report
        self.graph = graph if graph is not None else _Graph()
        self.alias: dict[str, str] = {}        # local name -> qualified name
        self.matrices: set[str] = set()        # names bound to an np.matrix
        self.eyes: set[str] = set()            # names bound to eye(n) / identity(n)
        self.factors: set[str] = set()         # names bound to the outputs of eigh/eig/svd
        self.functions: list[str] = []         # the enclosing function definitions
        self.assembled: set[int] = set()       # lines already flagged as an assembled inverse
        self.solved_eyes: set[str] = set()     # names bound to a solve against the identity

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

    def _machinery_import(self, node: ast.AST, name: str) -> None:
        if name.split(".")[0] in MACHINERY:
            self.review(node, f"imports {name} (a route to the grader's own machinery)")
        if name.split(".")[0] == "sys" and name.split(".")[-1] in SYS_MACHINERY:
            self.review(node, f"imports {name} (a route to the grader's own machinery)")
        if (priv := _private_module(name)) is not None:
            self.review(node, f"imports the private module {priv}")
        if _lapack_name(name):
            self.flag(node, f"imports the LAPACK inverse routine {name}")

    # functions: the call graph that decides where an identity right-hand side is allowed
    def visit_FunctionDef(self, node: ast.FunctionDef | ast.AsyncFunctionDef) -> None:
        self.functions.append(node.name)
        outer, self.solved_eyes = self.solved_eyes, set()   # a function's names are its own
        try:
            self.generic_visit(node)
        finally:
            self.functions.pop()
            self.solved_eyes = outer

    visit_AsyncFunctionDef = visit_FunctionDef      # type: ignore[assignment]

    @property
    def function(self) -> str | None:
        return self.functions[-1] if self.functions else None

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
            self._machinery_import(node, a.name)
        self.generic_visit(node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        mod = node.module or ""
        if node.level:                        # relative import: the student's own code
            self.generic_visit(node)
            return
        self._machinery_import(node, mod)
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
            elif _lapack_name(q):
                self.flag(node, f"imports the LAPACK inverse routine {q}")
            elif mod.split(".")[0] in ("sys", *MACHINERY) or _private_module(q):
                self._machinery_import(node, q)
            if mod.split(".")[0] == "importlib" or a.name == "import_module":
                self.review(node, f"imports {q} (dynamic imports)")
        self.generic_visit(node)

    # aliases by assignment -----------------------------------------------------
    def visit_Assign(self, node: ast.Assign) -> None:
        q = self.qual(node.value)
        is_matrix = self._is_matrix(node.value)
        is_eye = self._is_eye(node.value)
        factorised = (isinstance(node.value, ast.Call)
                      and _lib(self.qual(node.value.func))[-1:] in ([f] for f in FACTORISATIONS))
        solved_eye = self._identity_solve(node.value)
        for t in node.targets:
            if isinstance(t, ast.Name):
                (self.solved_eyes.add if solved_eye else self.solved_eyes.discard)(t.id)
                if q:
                    self.alias[t.id] = q
                if is_matrix:
                    self.matrices.add(t.id)
                (self.eyes.add if is_eye else self.eyes.discard)(t.id)
            elif isinstance(t, (ast.Tuple, ast.List)) and factorised:
                self.factors.update(e.id for e in t.elts if isinstance(e, ast.Name))
        self.generic_visit(node)

    def _is_eye(self, node: ast.AST) -> bool:
        if isinstance(node, ast.Call):
            return _lib(self.qual(node.func))[-1:] in (["eye"], ["identity"])
        return isinstance(node, ast.Name) and node.id in self.eyes

    def _identity_solve(self, node: ast.AST) -> bool:
        """``solve(A, I)`` or ``lstsq(A, I)[0]``: a solve whose right-hand side is the
        identity, other than ``solve_triangular`` (the inverse of a triangular factor is
        a whitening operator: ``L0^-1`` as the prior's pseudo-rows, ``B.T @ (B @ x0)``,
        is a correct style the fairness corpus holds)."""
        if isinstance(node, ast.Subscript):
            node = node.value
        if not (isinstance(node, ast.Call) and _lib(self.qual(node.func))[-1:]
                in ([s] for s in SOLVES - {"solve_triangular"})):
            return False
        rhs = node.args[1:] + [k.value for k in node.keywords if k.arg in ("b", "B")]
        return any(self._is_eye(a) for a in rhs)

    def _inverse_operand(self, node: ast.AST) -> str | None:
        """What a matrix-product operand is, if it is a solve against the identity (by
        name, transposed or not, or the call itself): its name, or ``"<call>"``."""
        if isinstance(node, ast.Attribute) and node.attr in ("T", "mT"):
            node = node.value
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                and node.func.attr == "transpose" and not node.args:
            node = node.func.value
        if isinstance(node, ast.Name) and node.id in self.solved_eyes:
            return node.id
        return "<call>" if self._identity_solve(node) else None

    def _inverse_in_product(self, node: ast.BinOp) -> None:
        """Issue 27, item 14: inside a covariance output, a solve against the identity is
        exempt as the covariance it computes (``X``, or ``X @ X.T`` of a triangular
        factor's inverse) -- not as a factor multiplied into something else, such as a
        gain formed as ``(H P).T @ solve(S, I)``: that is an inverse like any other."""
        left, right = self._inverse_operand(node.left), self._inverse_operand(node.right)
        if left is None and right is None:
            return
        if left == right and left != "<call>":
            return                                  # X.T @ X, X @ X.T: a covariance
        self.flag(node, "a solve against the identity multiplied into another matrix "
                  "(an inverse used as a factor, not returned as the covariance)")

    def _is_matrix(self, node: ast.AST) -> bool:
        if isinstance(node, ast.Call) and self.qual(node.func) in MATRIX_MAKERS:
            return True
        return isinstance(node, ast.Name) and node.id in self.matrices

    # uses ----------------------------------------------------------------------
    def visit_Attribute(self, node: ast.Attribute) -> None:
        q = self.qual(node)
        if _banned_name(q):
            self.flag(node, f"uses {q}")
        elif _lapack_name(q):
            self.flag(node, f"uses the LAPACK inverse routine {q}")
        elif node.attr in INTROSPECTION:
            self.review(node, f"reads .{node.attr} (looks inside functions, frames or "
                        "closures, where the grader's spy lives)")
        elif q and q.split(".")[0] == "sys" and node.attr in SYS_MACHINERY:
            self.review(node, f"uses {q} (a route to the grader's own machinery)")
        elif (priv := _private_module(q)) is not None and priv == q:
            self.review(node, f"uses the private module {priv}")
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
        if isinstance(node.op, ast.MatMult):
            self._assembled_inverse(node)
            self._inverse_in_product(node)
        self.generic_visit(node)

    def visit_Constant(self, node: ast.Constant) -> None:
        """Names in strings: ``attrgetter("linalg.inv")``, ``get_lapack_funcs(("getri",))``."""
        text = node.value
        if isinstance(text, str) and len(text) < 200 and DOTTED.match(text):
            parts = text.split(".")
            if len(parts) > 1 and parts[-1] in BANNED and any("linalg" in p for p in parts):
                self.flag(node, f"names an inverse in a string: {text!r}")
            elif LAPACK_INVERSE.match(parts[-1]):
                self.flag(node, f"names the LAPACK inverse routine {parts[-1]!r}")
            elif any(p in PRIVATE_LINALG for p in parts) and len(parts) > 1 \
                    or parts[0] in ("_umath_linalg", "_flapack", "_batched_linalg"):
                self.review(node, f"names a private linalg module in a string: {text!r}")
            elif parts[0] == "grader" or parts[-1] in INTROSPECTION:
                self.review(node, f"names the grader's machinery in a string: {text!r}")

    def _assembled_inverse(self, node: ast.BinOp) -> None:
        """``V @ diag(1 / w) @ V.T``: a product of a factorisation's outputs and nothing
        else, with a reciprocal in it, is that matrix's inverse."""
        if not self.factors or node.lineno in self.assembled:
            return
        names, reciprocal = set(), False
        for sub in ast.walk(node):
            if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Load):
                if not _lib(self.alias.get(sub.id)):
                    names.add(sub.id)
            elif isinstance(sub, ast.BinOp) and (isinstance(sub.op, ast.Div) or (
                    isinstance(sub.op, ast.Pow) and _negative(sub.right))):
                reciprocal = True
            elif isinstance(sub, ast.Call) and _lib(self.qual(sub.func))[-1:] == ["reciprocal"]:
                reciprocal = True
        if reciprocal and names and names <= self.factors:
            self.assembled.add(node.lineno)
            self.flag(node, "an inverse assembled from a factorisation "
                      f"({' @ '.join(sorted(names))} with a reciprocal)")

    def visit_Call(self, node: ast.Call) -> None:
        fq = self.qual(node.func)
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        callee = fname or (node.func.attr if isinstance(node.func, ast.Attribute) else None)
        if callee:
            self.graph.calls.setdefault(self.function, set()).add(callee)
        if fq and fq.endswith("matrix_power") and len(node.args) >= 2 and _negative(node.args[1]):
            self.flag(node, "matrix_power with a negative exponent (an inverse)")
        if _lib(fq)[-1:] in ([s] for s in SOLVES):
            rhs = node.args[1:] + [k.value for k in node.keywords if k.arg in ("b", "B")]
            if any(self._is_eye(a) for a in rhs):
                self.graph.pending.append(_Pending(Finding(
                    self.path, node.lineno, f"{fq.split('.')[-1]}(..., identity) "
                    "(solving against the identity is an inverse)"), self.function))
        if fq in ("operator.attrgetter", "operator.methodcaller") and not all(
                isinstance(a, ast.Constant) for a in node.args):
            self.review(node, f"dynamic access: {fq}(...) of a computed name")
        if fname in DYNAMIC_CALLS or (fq or "").endswith("import_module"):
            target = fname or fq
            if fname == "getattr" and len(node.args) >= 2:
                name = node.args[1]
                if isinstance(name, ast.Constant) and isinstance(name.value, str):
                    base = self.qual(node.args[0])
                    if name.value in BANNED and (base is None or base.split(".")[0] in LIB_ROOTS):
                        self.flag(node, f"getattr(..., {name.value!r})")
                    elif name.value in INTROSPECTION:
                        self.review(node, f"getattr(..., {name.value!r}) (looks inside "
                                    "functions, frames or closures)")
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


def _walk_deep(visitor: _Visitor, tree: ast.AST) -> BaseException | None:
    """``visitor.visit(tree)`` on a thread with a large stack and a raised recursion
    limit (a deeply nested expression needs a frame or three per level); the exception
    it ended with, or None.  Where no such thread can be started, the walk runs here,
    under the current limit (a tree too deep for it is then a finding, never a pass)."""
    failure: list[BaseException] = []

    def run() -> None:
        try:
            visitor.visit(tree)
        except (RecursionError, MemoryError) as exc:
            failure.append(exc)

    old_limit, old_stack = sys.getrecursionlimit(), threading.stack_size()
    try:
        threading.stack_size(WALK_STACK_BYTES)
        sys.setrecursionlimit(max(old_limit, WALK_FRAMES))
        walker = threading.Thread(target=run, name="noinv-walk")
        walker.start()
        walker.join()
    except (RuntimeError, ValueError, MemoryError):   # no thread of that size here
        sys.setrecursionlimit(old_limit)
        failure.clear()
        run()
    finally:
        threading.stack_size(old_stack)
        sys.setrecursionlimit(old_limit)
    return failure[0] if failure else None


def _unreadable(report: NoInvReport, path: str, why: str) -> None:
    finding = Finding(path, 1, UNREADABLE.format(why=why))
    report.violations.append(finding)
    report.review.append(finding)


def check_sources(sources: Mapping[str, str]) -> NoInvReport:
    """Check ``{path: source text}``; every file is parsed, none is run.

    A text may be a :class:`SourceText` (read by :func:`read_source` from the file's
    bytes, as intake and :func:`package_sources` read them).  A file with an
    encoding problem, or one that cannot be parsed or walked, is a violation and a
    review flag (:data:`UNREADABLE`).
    """
    report = NoInvReport()
    graph = _Graph()
    for path, text in sorted(sources.items()):
        if problem := _text_problem(text):
            _unreadable(report, path, problem)
        try:
            tree = ast.parse(str(text), filename=path)
        except SyntaxError as exc:
            _unreadable(report, path, f"it does not parse: {exc.msg}, line {exc.lineno}")
            continue
        except (ValueError, RecursionError, MemoryError) as exc:
            _unreadable(report, path, f"it does not parse ({type(exc).__name__})")
            continue
        if (failed := _walk_deep(_Visitor(path, report, graph), tree)) is not None:
            _unreadable(report, path, f"its syntax tree could not be walked "
                        f"({type(failed).__name__})")
    charged = graph.charged(COVARIANCE_OUTPUTS)
    report.violations += [p.finding for p in graph.pending if p.function in charged]
    report.violations.sort(key=lambda f: (f.path, f.line))
    return report


def package_sources(package_dir: Path) -> dict[str, str]:
    """``{<package>/<rel path>: text}`` of every ``.py`` file of a package folder, each
    read as CPython reads it (:func:`read_source`)."""
    package_dir = Path(package_dir)
    return {f"{package_dir.name}/{p.relative_to(package_dir).as_posix()}":
            read_source(p.read_bytes())
            for p in sorted(package_dir.rglob("*.py")) if "__pycache__" not in p.parts}


def check_package(package_dir: Path) -> NoInvReport:
    """:func:`check_sources` on every ``.py`` file of a package folder."""
    return check_sources(package_sources(package_dir))
