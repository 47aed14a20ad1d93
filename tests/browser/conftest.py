"""Fixtures for the browser tests (Playwright driving Debian's Chromium)."""

from simharness import browser, sim_page, site_url  # noqa: F401
