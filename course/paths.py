"""Where things are.  Every path the course writes is derived from here."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "_build"
HTML = BUILD / "html"
LEDGER_DIR = BUILD / "ledger"
FIGURES = BUILD / "figures"
BOOK = ROOT / "book"
