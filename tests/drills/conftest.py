"""Every drills test writes its history under a temporary directory, never the real home."""

import pytest


@pytest.fixture(autouse=True)
def _private_history(tmp_path, monkeypatch):
    monkeypatch.setenv("DRILLS_HOME", str(tmp_path / "drills-home"))
