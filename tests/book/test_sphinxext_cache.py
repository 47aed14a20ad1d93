"""pybtex's plugin lookups are cached by the book's Sphinx extension, and stay right."""

from __future__ import annotations

import pybtex.plugin as plugin
import sphinxcontrib.bibtex.plugin as bibtex_plugin

from course.book.sphinxext import cache_pybtex_plugins


def _counting(monkeypatch, module):
    """Count ``module.entry_points`` calls (the scan a lookup makes)."""
    calls = []
    real = module.entry_points

    def counted(*args, **kwargs):
        calls.append(kwargs.get("name"))
        return real(*args, **kwargs)
    monkeypatch.setattr(module, "entry_points", counted)
    return calls


def test_each_pybtex_plugin_is_looked_up_once_and_is_the_same_class(monkeypatch):
    uncached = plugin._load_entry_point("pybtex.style.formatting", "plain", use_aliases=True)
    cache_pybtex_plugins()
    plugin._load_entry_point.cache_clear()
    calls = _counting(monkeypatch, plugin)
    first = plugin.find_plugin("pybtex.style.formatting", "plain")
    assert calls, "the first lookup reads the entry points"
    seen = len(calls)
    assert plugin.find_plugin("pybtex.style.formatting", "plain") is first is uncached
    assert len(calls) == seen, "a second lookup scanned the entry points again"


def test_a_plugin_registered_at_run_time_is_found_after_a_cached_lookup(monkeypatch):
    cache_pybtex_plugins()
    monkeypatch.setattr(plugin, "_RUNTIME_PLUGINS", {})
    plain = plugin.find_plugin("pybtex.style.formatting", "plain")

    class Mine(plain):
        pass
    try:
        plugin.register_plugin("pybtex.style.formatting", "plain", Mine, force=True)
        assert plugin.find_plugin("pybtex.style.formatting", "plain") is Mine
    finally:
        plugin._load_entry_point.cache_clear()          # Mine must not outlive the test


def test_sphinxcontrib_bibtex_styles_are_looked_up_once(monkeypatch):
    cache_pybtex_plugins()
    bibtex_plugin._entry_points.cache_clear()
    calls = _counting(monkeypatch, bibtex_plugin)
    group = "sphinxcontrib.bibtex.style.referencing"
    style = bibtex_plugin.find_plugin(group, "author_year")
    assert bibtex_plugin.find_plugin(group, "author_year") is style
    assert len(calls) == 1
