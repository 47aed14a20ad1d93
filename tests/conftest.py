"""Shared fixtures for the project's own test suite."""

from __future__ import annotations

import json
import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from course.paths import BOOK, BUILD, LEDGER_DIR, ROOT  # noqa: E402


def _load_ledgers():
    if not LEDGER_DIR.exists():
        return {}
    return {p.stem: json.loads(p.read_text()) for p in sorted(LEDGER_DIR.glob("*.json"))}


@pytest.fixture(scope="session")
def ledgers():
    """The ledgers written by the last book build (``make test`` builds first)."""
    data = _load_ledgers()
    if not data:
        pytest.fail(f"no ledgers in {LEDGER_DIR}: run `make book` (make test does)")
    return data


@pytest.fixture(scope="session")
def printed(ledgers):
    """``printed[chapter][key]`` -> the value the lesson printed, as a float.

    Tests of the reference code compare against these: they are the lesson's
    numbers, not the implementation's own output.
    """
    out = {}
    for chapter, ledger in ledgers.items():
        out[chapter] = {e["key"]: e["printed_value"] for e in ledger["entries"]
                        if e["printed_value"] is not None}
    return out


@pytest.fixture(scope="session")
def root():
    return ROOT
