"""The execution cache cannot serve stale numbers when shared code changes, and the
parallel executor fills it under the keys myst-nb reads."""

import shutil

import pytest
from notebook_page import HEADER

from course.book.build import (
    CACHE,
    DEPENDENCIES,
    code_hash,
    execute_pages,
    invalidate_stale_cache,
    notebook_pages,
    read_notebook,
)
from course.paths import ROOT


def _mini_repo(tmp_path):
    root = tmp_path / "repo"
    (root / "course").mkdir(parents=True)
    (root / "course" / "model.py").write_text("Q = 0.1\n")
    (root / "labsolutions" / "nis_lab").mkdir(parents=True)
    (root / "labsolutions" / "nis_lab" / "core.py").write_text("def nis(): ...\n")
    (root / "requirements.lock").write_text("numpy==2\n")
    return root


def test_dependencies_cover_the_shared_code():
    for name in ("course", "labsolutions", "requirements.lock"):
        assert name in DEPENDENCIES
        assert (ROOT / name).exists()


def test_a_change_to_shared_code_empties_the_cache(tmp_path):
    root = _mini_repo(tmp_path)
    build = tmp_path / "_build"
    assert invalidate_stale_cache(root, build) is True            # first build: nothing cached
    kept = [build / ".jupyter_cache", build / ".doctrees", build / "jupyter_execute"]
    for folder in kept:
        folder.mkdir()
        (folder / "entry").write_text("cached")
    assert invalidate_stale_cache(root, build) is False           # nothing changed: kept
    assert all((folder / "entry").exists() for folder in kept)
    (root / "course" / "model.py").write_text("Q = 0.2\n")        # shared code moves
    assert invalidate_stale_cache(root, build) is True
    # the execution cache and Sphinx's record of up-to-date pages both go,
    # so every notebook is re-read and re-executed
    assert not any(folder.exists() for folder in kept)


def test_the_hash_sees_content_and_names(tmp_path):
    root = _mini_repo(tmp_path)
    h0 = code_hash(root)
    (root / "labsolutions" / "nis_lab" / "core.py").write_text("def nis(): return 1\n")
    h1 = code_hash(root)
    shutil.move(root / "course" / "model.py", root / "course" / "renamed.py")
    h2 = code_hash(root)
    assert len({h0, h1, h2}) == 3


def test_the_pages_executed_are_the_toc_notebooks():
    pages = {p.relative_to(ROOT).as_posix() for p in notebook_pages()}
    assert {"book/ch0_lying_filter.md", "book/ch1_covariance.md",
            "book/ch2_least_squares.md", "book/drills.md"} <= pages
    assert "book/errata.md" not in pages and "book/intro.md" not in pages


@pytest.mark.book
def test_the_parallel_executor_and_myst_nb_share_cache_keys():
    """After `make book`, every notebook page is answered by the cache under the key
    the executor computes: had myst-nb keyed a page differently, it would have executed
    it again itself and this lookup would miss."""
    from jupyter_cache import get_cache

    cache = get_cache(str(CACHE))
    missing = []
    for page in notebook_pages():
        try:
            cache.match_cache_notebook(read_notebook(page))
        except KeyError:
            missing.append(page.name)
    assert not missing, f"pages the build's cache cannot answer: {missing}"


PAGE = HEADER + """# A page

```{code-cell} ipython3
print(6 * 7)
```
"""


@pytest.mark.slow
def test_the_executor_runs_a_page_once_and_then_skips_it_until_it_changes(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(PAGE)
    cache, sources = tmp_path / "cache", tmp_path / "sources.json"
    first = execute_pages([page], jobs=1, cache_path=cache, sources_path=sources)
    assert list(first) == [str(page)]                          # executed and cached
    assert execute_pages([page], jobs=1, cache_path=cache, sources_path=sources) == {}
    page.write_text(PAGE + "\nA new paragraph; the code is the same.\n")
    assert execute_pages([page], jobs=1, cache_path=cache, sources_path=sources) == {}
    page.write_text(PAGE.replace("6 * 7", "6 * 9"))            # new code: executed again
    assert list(execute_pages([page], jobs=1, cache_path=cache, sources_path=sources)) == \
        [str(page)]


def test_the_notebook_test_agrees_with_myst_nb():
    """Our quick test and myst-nb's own classify every page of the book the same way."""
    from myst_nb.core.read import is_myst_markdown_notebook

    from course.book.build import is_notebook_page

    pages = sorted((ROOT / "book").rglob("*.md"))
    assert [is_notebook_page(p.read_text()) for p in pages] == \
        [is_myst_markdown_notebook(p.read_text()) for p in pages]
    assert is_notebook_page("---\nfile_format: mystnb\n---\n# x\n")
    assert not is_notebook_page("# no front matter\n")
    assert not is_notebook_page("---\njupytext:\n  text_representation:\n"
                                "    format_name: percent\n---\n")
