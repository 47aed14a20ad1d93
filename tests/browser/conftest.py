"""Fixtures for the browser tests (Playwright driving Debian's Chromium); see browsing.py."""

from browsing import browser, site_url, watched  # noqa: F401
