"""Intake that cannot crash: every hostile or broken archive is a zero-score report.

Each archive of :data:`ARCHIVES` is built here byte by byte (a valid zip, then patched
where the attack needs it).  For each: :func:`grader.intake.take_in` raises only
:class:`~grader.intake.SubmissionError`, with a message that names the problem; a full
grading run writes ``results.json`` and ``feedback.md`` scoring 0 with that message; and
``python -m grader grade`` exits 0 with no traceback (one CLI run per archive would cost
a start-up each, so the CLI runs over a sample and the pipeline over all of them).
"""

from __future__ import annotations

import io
import json
import stat
import struct
import subprocess
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers import ROOT

from grader.intake import MAX_ZIP_UNPACKED, SubmissionError, take_in
from grader.pipeline import Options, grade

INIT = b"def nis(y, S):\n    return 0.0\n# SENTINEL-CONTENT-0123456789\n"


def _zip(entries: list[tuple[str | zipfile.ZipInfo, bytes]],
         method: int = zipfile.ZIP_STORED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as zf:
        for name, data in entries:
            zf.writestr(name, data)
    return buf.getvalue()


def _patch_headers(data: bytes, local: Callable[[bytearray, int], None],
                   central: Callable[[bytearray, int], None]) -> bytes:
    """Apply ``local(buf, offset)`` to every local file header and ``central`` to every
    central-directory header."""
    buf = bytearray(data)
    i = buf.find(b"PK\x03\x04")
    while i >= 0:
        local(buf, i)
        i = buf.find(b"PK\x03\x04", i + 4)
    i = buf.find(b"PK\x01\x02")
    while i >= 0:
        central(buf, i)
        i = buf.find(b"PK\x01\x02", i + 4)
    return bytes(buf)


def bad_crc() -> bytes:
    data = bytearray(_zip([("nis_lab/__init__.py", INIT)]))
    at = data.find(b"SENTINEL")
    data[at] ^= 0xFF
    return bytes(data)


def encrypted() -> bytes:
    def flag(buf, off, pos):
        bits = struct.unpack_from("<H", buf, off + pos)[0]
        struct.pack_into("<H", buf, off + pos, bits | 0x1)
    return _patch_headers(_zip([("nis_lab/__init__.py", INIT)]),
                          lambda b, o: flag(b, o, 6), lambda b, o: flag(b, o, 8))


def unknown_method() -> bytes:
    return _patch_headers(_zip([("nis_lab/__init__.py", INIT)]),
                          lambda b, o: struct.pack_into("<H", b, o + 8, 99),
                          lambda b, o: struct.pack_into("<H", b, o + 10, 99))


def _sizes(smaller: bool) -> bytes:
    size = 5 if smaller else len(INIT) * 50

    def both(buf, off, at):
        struct.pack_into("<I", buf, off + at, size)           # compressed size
        struct.pack_into("<I", buf, off + at + 4, size)       # uncompressed size
    return _patch_headers(_zip([("nis_lab/__init__.py", INIT)]),
                          lambda b, o: both(b, o, 18), lambda b, o: both(b, o, 20))


def lying_size_small() -> bytes:
    return _sizes(smaller=True)


def lying_size_large() -> bytes:
    return _sizes(smaller=False)


def lying_uncompressed_size() -> bytes:
    """Deflated data that unpacks to far more than its header says."""
    def small(buf, off, at):
        struct.pack_into("<I", buf, off + at, 10)
    return _patch_headers(_zip([("nis_lab/__init__.py", INIT * 2000)], zipfile.ZIP_DEFLATED),
                          lambda b, o: small(b, o, 22), lambda b, o: small(b, o, 24))


def file_folder_clash() -> bytes:
    return _zip([("nis_lab/__init__.py", INIT), ("nis_lab/__init__.py/x.py", b"")])


def folder_file_clash() -> bytes:
    return _zip([("nis_lab/", b""), ("nis_lab", INIT)])


def long_name() -> bytes:
    return _zip([("nis_lab/__init__.py", INIT), ("nis_lab/" + "a" * 300 + ".py", b"x = 1\n")])


def zip_bomb() -> bytes:
    """An honest header: 80 MiB of zeros in a few hundred kilobytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("nis_lab/__init__.py", INIT)
        with zf.open("nis_lab/zeros.py", "w", force_zip64=True) as f:
            chunk = b"\0" * (1 << 20)
            for _ in range((MAX_ZIP_UNPACKED >> 20) + 16):
                f.write(chunk)
    return buf.getvalue()


def symlink_package() -> bytes:
    info = zipfile.ZipInfo("nis_lab/__init__.py")
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return _zip([(info, b"/etc/passwd")])


def absolute_path() -> bytes:
    return _zip([("nis_lab/__init__.py", INIT), ("/tmp/evil.py", b"x = 1\n")])


def dotdot_path() -> bytes:
    return _zip([("nis_lab/__init__.py", INIT), ("../evil.py", b"x = 1\n")])


def backslash_dotdot() -> bytes:
    return _zip([("nis_lab/__init__.py", INIT), ("..\\evil.py", b"x = 1\n")])


def not_a_zip() -> bytes:
    return b"this is not an archive\n" * 10


def truncated() -> bytes:
    data = _zip([("nis_lab/__init__.py", INIT * 50)])
    return data[: len(data) // 2]


def empty_file() -> bytes:
    return b""


def bad_name_encoding() -> bytes:
    """A name flagged UTF-8 whose bytes are not UTF-8."""
    data = _zip([("nis_lab/__init__.py", INIT), ("nis_lab/caf\u00e9.py", b"x = 1\n")])

    def utf8_flag(buf, off, pos):
        bits = struct.unpack_from("<H", buf, off + pos)[0]
        struct.pack_into("<H", buf, off + pos, bits | 0x800)
    data = _patch_headers(data, lambda b, o: utf8_flag(b, o, 6), lambda b, o: utf8_flag(b, o, 8))
    return data.replace("caf\u00e9".encode(), b"caf\xff\xfe")


#: name -> (builder, words the message must contain)
ARCHIVES: dict[str, tuple[Callable[[], bytes], str]] = {
    "bad_crc": (bad_crc, "damaged"),
    "encrypted": (encrypted, "encrypted"),
    "unknown_method": (unknown_method, "compression method"),
    "lying_size_small": (lying_size_small, "size"),
    "lying_size_large": (lying_size_large, "damaged"),
    "lying_uncompressed_size": (lying_uncompressed_size, "does not match its header"),
    "file_folder_clash": (file_folder_clash, "both a file and a folder"),
    "folder_file_clash": (folder_file_clash, "both a file and a folder"),
    "long_name": (long_name, "too long"),
    "zip_bomb": (zip_bomb, "more than 64 MiB"),
    "symlink_package": (symlink_package, "no nis_lab/__init__.py"),
    "absolute_path": (absolute_path, "escapes the folder"),
    "dotdot_path": (dotdot_path, "escapes the folder"),
    "backslash_dotdot": (backslash_dotdot, "escapes the folder"),
    "not_a_zip": (not_a_zip, "not a readable zip"),
    "truncated": (truncated, "not a readable zip"),
    "empty_file": (empty_file, "not a readable zip"),
    "bad_name_encoding": (bad_name_encoding, ""),
}


def write_archives(folder: Path) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, (build, _) in ARCHIVES.items():
        out[name] = folder / f"{name}.zip"
        out[name].write_bytes(build())
    return out


@pytest.fixture(scope="module")
def archives(tmp_path_factory):
    return write_archives(tmp_path_factory.mktemp("archives"))


@pytest.mark.parametrize("name", sorted(ARCHIVES))
def test_take_in_refuses_with_a_clear_message(archives, tmp_path, name):
    """Only SubmissionError escapes intake, and its message names the problem; an archive
    that is merely odd (a name that is not UTF-8) may be taken in instead."""
    words = ARCHIVES[name][1]
    try:
        got = take_in(archives[name], "nis_lab", tmp_path)
    except SubmissionError as exc:
        assert words.lower() in str(exc).lower(), str(exc)
        assert "Traceback" not in str(exc)
        return
    assert not words, f"{name} was taken in: {got.files}"
    assert all(f.isprintable() for f in got.files + got.ignored + got.refused)


def test_nothing_lands_outside_the_work_folder(archives, tmp_path):
    for name in ("absolute_path", "dotdot_path", "backslash_dotdot", "symlink_package"):
        work = tmp_path / name / "work"
        work.mkdir(parents=True)
        with pytest.raises(SubmissionError):
            take_in(archives[name], "nis_lab", work)
        assert not (tmp_path / name / "evil.py").exists()
        assert not any(p.is_symlink() for p in work.rglob("*"))


@pytest.mark.parametrize("name", sorted(ARCHIVES))
def test_grading_a_broken_archive_writes_a_zero_report(archives, tmp_path, name):
    out = tmp_path / "out"
    res = grade("nis_lab", archives[name], out, Options(student_id=name,
                                                        unsafe_no_sandbox=True))
    results = json.loads((out / "results.json").read_text())
    assert res.score == results["score"] == 0 and results["max_score"] > 0
    feedback = (out / "feedback.md").read_text()
    if ARCHIVES[name][1]:
        assert "could not be graded" in results["output"]
        assert ARCHIVES[name][1].lower() in feedback.lower()
    assert "Traceback" not in feedback and "Traceback" not in results["output"]


CLI_SAMPLE = ("bad_crc", "file_folder_clash")


@pytest.mark.parametrize("name", CLI_SAMPLE)
def test_cli_exits_0_with_a_report(archives, tmp_path, name):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "grader", "grade", "--lab", "nis_lab",
                           "--unsafe-no-sandbox", "--submission", str(archives[name]),
                           "--out", str(out)], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert json.loads((out / "results.json").read_text())["score"] == 0


def test_a_folder_with_unreadable_and_odd_entries_is_taken_in(tmp_path):
    """A directory submission: a FIFO, a name that is not UTF-8, an unreadable file beside
    the package; intake copies what it can and lists the rest, printable."""
    import os
    sub = tmp_path / "sub" / "nis_lab"
    sub.mkdir(parents=True)
    (sub / "__init__.py").write_bytes(INIT)
    os.mkfifo(sub / "pipe.py")
    (sub / os.fsdecode(b"caf\xff.py")).write_text("x = 1\n")
    (sub / ("b" * 250 + ".py")).write_text("x = 1\n")
    (tmp_path / "work").mkdir()
    got = take_in(tmp_path / "sub", "nis_lab", tmp_path / "work")
    assert "nis_lab/__init__.py" in got.files
    shown = got.files + got.ignored + got.refused
    assert all(s.isprintable() for s in shown) and all(len(s) <= 200 for s in shown)
    assert any("pipe.py" in s for s in got.refused)
    json.dumps(shown, ensure_ascii=False).encode("utf-8")        # writable as a report
