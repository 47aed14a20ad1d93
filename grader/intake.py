"""Turn whatever a student handed in into a clean copy of their package.

The submission is a folder (or a ``.zip`` of one) holding ``<lab>/`` as
``labs/<lab>/`` is laid out, or -- when there is no ``<lab>/`` package in it -- the
package's own files at its top level (``__init__.py`` and the modules beside it, as a
Gradescope upload of the files rather than their folder lands), taken as ``<lab>/``.
It is never installed (a build backend runs code) and never imported here.  Only
regular ``.py`` files inside the package folder whose names are plain identifiers
are copied; everything else is listed as ignored or refused, and a zip entry that
would land outside the extraction folder refuses the whole archive.

Intake cannot crash: whatever is wrong with an archive (a bad CRC, an encryption
flag, an unknown compression method, a size that lies, a name that is both a file
and a folder, a name too long for the file system, a bomb, links, absolute or
``..`` paths, a name that is not UTF-8) and whatever fails while a folder is read
ends as :class:`SubmissionError` with a message a student can act on, which the
pipeline turns into a zero-score report (exit status 0).  Names shown in a report
are made printable and cut to :data:`SHOWN_NAME` characters.
"""

from __future__ import annotations

import os
import stat
import sys
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from .noinv import SourceText, read_source

MAX_FILE = 256 << 10           # one source file
MAX_TOTAL = 2 << 20            # all copied sources
MAX_FILES = 64
MAX_ZIP_ENTRIES = 2000
MAX_ZIP_UNPACKED = 64 << 20
MAX_NAME_BYTES = 255           # one path component, as Linux file systems allow
MAX_PATH_CHARS = 1024          # one entry's whole name
SHOWN_NAME = 120               # characters of a name shown in a report
#: compression methods Python's zipfile reads
METHODS = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "deflate",
           zipfile.ZIP_BZIP2: "bzip2", zipfile.ZIP_LZMA: "lzma"}
#: what reading a damaged archive can raise, besides OSError
_ZIP_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, zlib.error, ValueError,
               NotImplementedError, RuntimeError, UnicodeError, OverflowError, KeyError)

# Files whose mere presence changes how Python or pytest start up.
REFUSED_NAMES = {"conftest.py", "sitecustomize.py", "usercustomize.py", "setup.py",
                 "setup.cfg", "pyproject.toml", "pytest.ini", "tox.ini", "__main__.py"}
SHADOW_ROOTS = {"numpy", "scipy", "pytest", "_pytest", "pluggy", "grader", "sandbox",
                "course"} | set(sys.stdlib_module_names)


class SubmissionError(Exception):
    """The submission cannot be graded at all (bad archive, no package)."""


class NoPackage(SubmissionError):
    """No ``<lab>/__init__.py`` anywhere (only this case may fall back to a flat layout:
    two packages, or a linked one, stay refused)."""


def shown(name: str) -> str:
    """A name as a report may show it: printable (escapes for the rest), cut to size."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in
                   name.encode("utf-8", "surrogateescape").decode("utf-8", "replace"))
    return text if len(text) <= SHOWN_NAME else text[:SHOWN_NAME] + f"... ({len(text)} chars)"


@dataclass
class Intake:
    package_dir: Path                      # the copy: <dest>/<lab>/
    root: Path                             # <dest>, to put on sys.path
    files: list[str] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)
    refused: list[str] = field(default_factory=list)
    #: rel path -> the file's text as CPython decodes it, with its bytes (noinv.SourceText)
    sources: dict[str, SourceText] = field(default_factory=dict)
    #: the package's files were handed in at the submission's top level (no <lab>/ folder)
    flat: bool = False


def safe_extract(archive: Path, dest: Path) -> None:
    """Extract a zip, refusing absolute paths, '..', links, bombs and damaged entries."""
    try:
        _extract(archive, dest)
    except SubmissionError:
        raise
    except OSError as exc:
        raise SubmissionError(f"the archive could not be unpacked ({exc.strerror or exc})"
                              ) from None
    except _ZIP_ERRORS as exc:
        raise SubmissionError(f"the archive is damaged and could not be read "
                              f"({type(exc).__name__}: {shown(str(exc))})") from None


def _check_entry(info: zipfile.ZipInfo, name: str) -> None:
    """Refuse what zipfile would choke on, with the reason, before reading anything."""
    if info.flag_bits & 0x1:
        raise SubmissionError(f"archive entry {shown(name)!r} is encrypted (password-"
                              "protected); hand in an archive without a password")
    if info.compress_type not in METHODS:
        raise SubmissionError(f"archive entry {shown(name)!r} uses compression method "
                              f"{info.compress_type}, which the grader cannot read; use "
                              "plain zip (deflate)")
    if len(name) > MAX_PATH_CHARS or any(len(p.encode("utf-8", "surrogateescape"))
                                         > MAX_NAME_BYTES for p in name.split("/")):
        raise SubmissionError(f"archive entry name too long: {shown(name)!r}")
    if info.file_size < 0 or info.compress_size < 0:
        raise SubmissionError(f"archive entry {shown(name)!r} declares a negative size")


def _extract(archive: Path, dest: Path) -> None:
    try:
        zf = zipfile.ZipFile(archive)
    except (*_ZIP_ERRORS, OSError) as exc:
        raise SubmissionError(f"not a readable zip archive ({shown(str(exc))})") from None
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_ZIP_ENTRIES:
            raise SubmissionError(f"archive has {len(infos)} entries (limit {MAX_ZIP_ENTRIES})")
        total = 0
        dest_real = dest.resolve()
        plan = []
        files: set[PurePosixPath] = set()
        folders: set[PurePosixPath] = set()
        for info in infos:
            name = info.filename.replace("\\", "/")
            p = PurePosixPath(name)
            if p.is_absolute() or ".." in p.parts or (p.parts and ":" in p.parts[0]):
                raise SubmissionError(f"archive entry escapes the folder: {shown(info.filename)!r}")
            _check_entry(info, name)
            target = (dest / Path(*p.parts)).resolve() if p.parts else dest_real
            if dest_real not in target.parents and target != dest_real:
                raise SubmissionError(f"archive entry escapes the folder: {shown(info.filename)!r}")
            mode = (info.external_attr >> 16) & 0o170000
            if mode == stat.S_IFLNK:
                plan.append((info, None))          # never materialise a link
                continue
            if p.parts:
                folders.update(p.parents)
                (folders if info.is_dir() else files).add(p)
            total += info.file_size
            if total > MAX_ZIP_UNPACKED:
                raise SubmissionError("archive unpacks to more than 64 MiB")
            plan.append((info, target))
        clash = sorted(files & folders)
        if clash:
            raise SubmissionError(f"archive entry {shown(str(clash[0]))!r} is both a file and "
                                  "a folder")
        for info, target in plan:
            if target is None or info.is_dir():
                if target is not None:
                    target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                with zf.open(info) as src:
                    # read at most the declared size + 1 byte: a lying header stops here
                    data = src.read(min(info.file_size, MAX_ZIP_UNPACKED) + 1)
            except zipfile.BadZipFile as exc:
                why = ("its size or checksum does not match its header"
                       if "CRC" in str(exc) else shown(str(exc)))
                raise SubmissionError(f"the archive is damaged: entry {shown(info.filename)!r}"
                                      f" is corrupt ({why})") from None
            except EOFError:
                raise SubmissionError(f"the archive is damaged: entry {shown(info.filename)!r}"
                                      " ends before its declared size") from None
            if len(data) > info.file_size:
                raise SubmissionError(f"archive entry larger than declared: "
                                      f"{shown(info.filename)!r}")
            with open(target, "wb") as out:
                out.write(data)


def find_package(root: Path, lab: str) -> Path:
    """The folder D with D/<lab>/__init__.py, searched to depth 3, shallowest first."""
    for depth in range(4):
        hits = []
        for d in _dirs_at(root, depth):
            cand = d / lab / "__init__.py"
            if (d / lab).is_symlink() or cand.is_symlink():
                raise SubmissionError(f"{lab}/ or {lab}/__init__.py is a symlink: refused")
            if cand.is_file():
                hits.append(d / lab)
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise SubmissionError(f"more than one {lab}/ package in the submission")
    raise NoPackage(f"no {lab}/__init__.py found in the submission (upload the {lab} "
                          f"folder, or all the files inside it: __init__.py and the modules "
                          f"beside it)")


def is_flat(root: Path) -> bool:
    """True when ``root`` itself is the package: its ``__init__.py`` at the top level, as a
    Gradescope upload of the package's files (dragged, not their folder) lands.

    Only the top level counts (not a folder below it): a folder of another name holding
    an ``__init__.py`` is more likely another lab or a copy than this lab's package, and is
    left to :func:`find_package`'s "no package" message.
    """
    init = root / "__init__.py"
    if init.is_symlink():
        raise SubmissionError("__init__.py is a symlink: refused")
    return init.is_file()


def _dirs_at(root: Path, depth: int) -> list[Path]:
    level = [root]
    for _ in range(depth):
        nxt = []
        for d in level:
            try:
                for c in sorted(d.iterdir()):
                    if c.is_dir() and not c.is_symlink() and not c.name.startswith("."):
                        nxt.append(c)
            except OSError:
                pass
        level = nxt[:200]
    return level


def copy_package(pkg: Path, dest: Path, lab: str, flat: bool = False) -> Intake:
    """Copy the whitelisted sources of ``pkg`` to ``dest/<lab>/``.

    ``flat``: ``pkg`` is the submission's own top folder (:func:`is_flat`).  Its files are
    taken under exactly the rules of a package folder's (what is refused inside a package
    is refused here, nothing beside the package is ever copied), and there is no "beside"
    to report: the folder's parent is not the student's.
    """
    out = dest / lab
    out.mkdir(parents=True)
    intake = Intake(package_dir=out, root=dest, flat=flat)
    total = 0
    # also report what sits beside the package: it is never copied
    for sib in [] if flat else sorted(pkg.parent.iterdir()):
        if sib == pkg:
            continue
        rel = shown(sib.name)
        if sib.is_symlink():
            intake.refused.append(f"{rel} (symlink)")
        elif sib.name in REFUSED_NAMES or sib.suffix == ".pth":
            intake.refused.append(f"{rel} (changes how Python or pytest start)")
        elif sib.suffix == ".py" and sib.stem in SHADOW_ROOTS:
            intake.refused.append(f"{rel} (shadows the module {sib.stem})")
        else:
            intake.ignored.append(rel)
    for dirpath, dirnames, filenames in os.walk(pkg, followlinks=False):
        d = Path(dirpath)
        rel_d = d.relative_to(pkg)
        keep = []
        for name in sorted(dirnames):
            sub = d / name
            rel = shown(f"{lab}/{(rel_d / name).as_posix()}")
            if sub.is_symlink():
                intake.refused.append(f"{rel} (symlink)")
            elif name == "__pycache__" or name.startswith("."):
                intake.ignored.append(rel)
            elif not name.isidentifier():
                intake.ignored.append(rel)
            else:
                keep.append(name)
        dirnames[:] = keep
        for name in sorted(filenames):
            src = d / name
            rel = shown(f"{lab}/{(rel_d / name).as_posix()}")
            if src.is_symlink():
                intake.refused.append(f"{rel} (symlink)")
                continue
            if name in REFUSED_NAMES or name.endswith(".pth"):
                intake.refused.append(f"{rel} (changes how Python or pytest start)")
                continue
            if not name.endswith(".py") or not name[:-3].isidentifier():
                intake.ignored.append(rel)
                continue
            st = src.lstat()
            if not stat.S_ISREG(st.st_mode):
                intake.refused.append(f"{rel} (not a regular file)")
                continue
            if st.st_size > MAX_FILE or total + st.st_size > MAX_TOTAL \
                    or len(intake.files) >= MAX_FILES:
                intake.refused.append(f"{rel} (too large)")
                continue
            try:
                data = src.read_bytes()[:MAX_FILE + 1]
            except OSError:
                intake.refused.append(f"{rel} (could not be read)")
                continue
            if len(data) > MAX_FILE:
                intake.refused.append(f"{rel} (too large)")
                continue
            total += len(data)
            target = out / rel_d / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
            intake.files.append(rel)
            # read as CPython will read the copy (its coding cookie obeyed, the bytes kept
            # for the seed digest): what the no-inverse check reads is what runs
            intake.sources[rel] = read_source(data)
    return intake


def take_in(submission: Path, lab: str, work: Path) -> Intake:
    """Extract (if zipped), locate and copy; ``work`` is a fresh private folder.  Raises
    :class:`SubmissionError` only, whatever the submission holds."""
    try:
        return _take_in(Path(submission), lab, Path(work))
    except SubmissionError:
        raise
    except RecursionError:
        raise SubmissionError("the submission's folders are nested too deeply") from None
    except OSError as exc:
        raise SubmissionError(f"the submission could not be read ({exc.strerror or exc})"
                              ) from None
    except Exception as exc:             # intake never crashes: the last net, said plainly
        raise SubmissionError(f"the submission could not be read ({type(exc).__name__}: "
                              f"{shown(str(exc))})") from None


def _take_in(submission: Path, lab: str, work: Path) -> Intake:
    if submission.is_symlink():
        raise SubmissionError("the submission itself is a symlink")
    if submission.is_file() and submission.suffix.lower() == ".zip":
        unpacked = work / "unpacked"
        unpacked.mkdir()
        safe_extract(submission, unpacked)
        root = unpacked
    elif submission.is_dir():
        root = submission
    else:
        raise SubmissionError(f"{shown(submission.name)}: neither a folder nor a .zip")
    try:
        pkg, flat = find_package(root, lab), False
    except NoPackage:
        # no <lab>/ package anywhere: the package's own files at the top level are the
        # package (a <lab>/ folder, wherever it is, always wins over this)
        if not is_flat(root):
            raise
        pkg, flat = root, True
    dest = work / "sub"
    dest.mkdir()
    intake = copy_package(pkg, dest, lab, flat=flat)
    if f"{lab}/__init__.py" not in intake.files:
        raise SubmissionError(f"{lab}/__init__.py was refused ({', '.join(intake.refused)})")
    return intake
