"""The leak check: nothing of the instructor side in what students are given.

What counts as a leak (each a :class:`Secret` with the place it comes from):

* a **solution line** -- a line between ``### BEGIN SOLUTION`` and
  ``### END SOLUTION`` in a reference package under ``labsolutions/``, unless
  the same line also appears in the student stub (a ``return out`` both share
  tells nothing) or is too short to identify anything;
* a **hidden test's name, docstring or ``fail`` message** from
  ``grader/suites/`` -- what a student sees only after grading;
* a **hidden expected value** -- a number literal of a hidden suite with at least
  five significant digits that appears nowhere public (the stubs, the public
  checks, the book's sources): the lesson's numbers are in the book anyway, a
  number only a hidden test knows is an answer;
* an **instructor-side file** -- any path under ``labsolutions/`` or
  ``grader/suites/``, a compiled reference module, or an instructor-only page
  (``instructor_guide.html`` and its sources).

Text is compared after normalisation (HTML tags dropped and entities decoded,
whitespace runs collapsed), so a line rendered into a page or printed into a
notebook's output is found as well as a copied file.
"""

from __future__ import annotations

import ast
import html
import io
import json
import re
import zipfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from course.paths import ROOT

#: A solution line shorter than this (after normalisation) identifies nothing.
MIN_LINE = 24
#: A hidden number with fewer significant digits is a round value, not an answer.
MIN_DIGITS = 5
#: Files read as text (everything else is checked by name only).
TEXT_SUFFIXES = {".py", ".md", ".txt", ".html", ".htm", ".js", ".json", ".ipynb", ".ini",
                 ".cfg", ".toml", ".csv", ".tex", ".rst", ".yml", ".yaml", ".sh", ""}
INSTRUCTOR_PARTS = ("labsolutions", "grader/suites")
#: Pages only the instructor's site has (any file of the bundle so named: the page, its
#: ``_sources`` copy, a notebook); :mod:`course.release.edition` leaves them out.
INSTRUCTOR_PAGE_NAMES = ("instructor_guide",)

_TAG = re.compile(r"<[^>]+>")
_SPACE = re.compile(r"\s+")
_NUMBER = re.compile(r"(?<![\w.])\d+\.\d+(?:[eE][-+]?\d+)?")


@dataclass(frozen=True)
class Secret:
    """One thing that must not reach a student."""

    kind: str          # "solution line", "hidden test text", "hidden value"
    text: str          # normalised text searched for
    origin: str        # where it comes from, "path:line"


@dataclass(frozen=True)
class Leak:
    """A secret found in the bundle (or an instructor-side file in it)."""

    kind: str
    where: str         # the bundle file
    origin: str
    text: str

    def __str__(self) -> str:
        return f"{self.where}: {self.kind} from {self.origin}: {self.text[:80]!r}"


def normalise(text: str, markup: bool = False) -> str:
    """Collapse whitespace; for ``markup`` (HTML) first drop tags and decode entities."""
    if markup:
        text = html.unescape(_TAG.sub(" ", text))
    return _SPACE.sub(" ", text).strip()


def squeeze(text: str, markup: bool = False) -> str:
    """*All* whitespace removed; for ``markup`` (HTML) tags dropped and entities decoded.

    The form in which lines and sentences are compared: syntax highlighting
    wraps every token of a code line in its own element, so a line rendered
    into a page keeps its characters but not its spacing.
    """
    if markup:
        text = html.unescape(_TAG.sub("", text))
    return _SPACE.sub("", text)


def _notebook_text(data: str) -> tuple[str, str]:
    """A notebook's cell sources and outputs as (plain text, HTML) -- its JSON unescaped."""
    try:
        nb = json.loads(data)
    except ValueError:
        return data, ""
    plain, markup = [], []
    for cell in nb.get("cells", []):
        plain.append("".join(cell.get("source", "")))
        for out in cell.get("outputs", []):
            plain.append("".join(out.get("text", "")))
            for mime, value in out.get("data", {}).items():
                text = "".join(value) if isinstance(value, list) else str(value)
                (markup if "html" in mime else plain).append(text)
    return "\n".join(plain), "\n".join(markup)


def _solution_regions(path: Path) -> Iterator[tuple[int, str]]:
    inside = False
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if "### BEGIN SOLUTION" in line:
            inside = True
        elif "### END SOLUTION" in line:
            inside = False
        elif inside:
            yield n, line


def _public_text(root: Path) -> str:
    parts = []
    for base in (root / "labs", root / "book"):
        for p in sorted(base.rglob("*")):
            if p.is_file() and p.suffix in {".py", ".md", ".ini", ".bib"}:
                parts.append(p.read_text(errors="replace"))
    return normalise("\n".join(parts))


def solution_secrets(root: Path = ROOT) -> list[Secret]:
    """Every identifying line of a solution region of the reference packages."""
    stubs = normalise("\n".join(p.read_text() for p in (root / "labs").rglob("*.py")))
    out = []
    for path in sorted((root / "labsolutions").rglob("*.py")):
        for n, line in _solution_regions(path):
            text = normalise(line)
            if len(text) < MIN_LINE or text in stubs:
                continue
            out.append(Secret("solution line", text, f"{path.relative_to(root)}:{n}"))
    return out


def _grade_marker_fail(node: ast.FunctionDef) -> str | None:
    for dec in node.decorator_list:
        if isinstance(dec, ast.Call) and ast.unparse(dec.func).endswith("mark.grade"):
            for kw in dec.keywords:
                if kw.arg == "fail" and isinstance(kw.value, ast.Constant):
                    return str(kw.value.value)
    return None


def hidden_test_secrets(root: Path = ROOT) -> list[Secret]:
    """Names, docstrings and ``fail`` messages of the hidden tests, and their hidden numbers."""
    public = _public_text(root)
    out = []
    for path in sorted((root / "grader" / "suites").rglob("test_*.py")):
        source = path.read_text()
        where = str(path.relative_to(root))
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
                origin = f"{where}:{node.lineno}"
                out.append(Secret("hidden test text", node.name, origin))
                doc = ast.get_docstring(node)
                if doc:
                    first = normalise(doc.split("\n\n")[0])
                    if first not in public:
                        out.append(Secret("hidden test text", first, origin))
                fail = _grade_marker_fail(node)
                if fail and normalise(fail) not in public:
                    out.append(Secret("hidden test text", normalise(fail), origin))
        for n, line in enumerate(source.splitlines(), 1):
            for m in _NUMBER.finditer(line):
                digits = m.group(0).split("e")[0].split("E")[0].replace(".", "").lstrip("0")
                if len(digits) >= MIN_DIGITS and m.group(0) not in public:
                    out.append(Secret("hidden value", m.group(0), f"{where}:{n}"))
    return out


def secrets(root: Path = ROOT) -> list[Secret]:
    """Everything the leak check looks for."""
    return solution_secrets(root) + hidden_test_secrets(root)


def _files(bundle: Path) -> Iterator[tuple[str, bytes]]:
    if bundle.is_file() and bundle.suffix == ".zip":
        with zipfile.ZipFile(bundle) as z:
            for name in z.namelist():
                if not name.endswith("/"):
                    yield name, z.read(name)
        return
    for p in sorted(bundle.rglob("*")):
        if p.is_file():
            yield p.relative_to(bundle).as_posix(), p.read_bytes()


def _texts(name: str, data: bytes) -> Iterable[tuple[str, str]]:
    if Path(name).suffix == ".zip":                 # a bundle inside the bundle
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            for inner in z.namelist():
                yield from _texts(f"{name}!{inner}", z.read(inner))
        return
    suffix = Path(name).suffix
    if suffix in TEXT_SUFFIXES:
        text = data.decode("utf-8", errors="replace")
        if suffix == ".ipynb":
            plain, markup = _notebook_text(text)
            yield normalise(plain), squeeze(plain)
            yield normalise(markup, True), squeeze(markup, True)
        else:
            markup = suffix in {".html", ".htm"}
            yield normalise(text, markup), squeeze(text, markup)


def check(bundle: Path, root: Path = ROOT) -> list[Leak]:
    """Every leak in ``bundle`` (a folder or a ``.zip``); empty means clean.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "notes.md").write_text("nothing secret here")
    ...     check(Path(d))
    []
    """
    needles = [(s, squeeze(s.text), s.kind == "hidden value" or s.text.isidentifier())
               for s in secrets(root)]
    leaks = []
    for name, data in _files(Path(bundle)):
        posix = "/" + name
        if (any(f"/{part}/" in posix for part in INSTRUCTOR_PARTS) or name.endswith(".pyc")
                or any(Path(name).name.startswith(page + ".") for page in INSTRUCTOR_PAGE_NAMES)):
            leaks.append(Leak("instructor-side file", name, name, name))
            continue
        for spaced, squeezed in _texts(name, data):
            for s, needle, token in needles:
                if token:                        # a name or a number: a whole token
                    if s.text in spaced and re.search(
                            rf"(?<![\w.]){re.escape(s.text)}(?![\w]|\.\d)", spaced):
                        leaks.append(Leak(s.kind, name, s.origin, s.text))
                elif needle in squeezed:         # a line or a sentence, however it is spaced
                    leaks.append(Leak(s.kind, name, s.origin, s.text))
    return leaks


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m course.release.leaks",
                                 description="Fail if a student bundle holds instructor material.")
    ap.add_argument("bundle", type=Path, help="the bundle folder or .zip")
    args = ap.parse_args(argv)
    leaks = check(args.bundle)
    for leak in leaks:
        print(leak)
    n = len(secrets())
    print(f"leak check: {len(leaks)} leak(s) in {args.bundle} ({n} secrets looked for)")
    return 1 if leaks else 0


if __name__ == "__main__":
    raise SystemExit(main())
