"""Say which irls_lab is under test, so a mix-up of packages is visible at once."""

from pathlib import Path

import irls_lab

HERE = Path(__file__).resolve().parent.parent
PACKAGE = Path(irls_lab.__file__).resolve().parent


def pytest_report_header(config):
    where = "your stub package" if PACKAGE == HERE / "irls_lab" else "NOT the stub in this folder"
    return f"testing irls_lab from {PACKAGE} ({where})"
