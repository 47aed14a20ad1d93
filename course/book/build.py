"""``make book``: execute every chapter and build the HTML into ``_build/html``.

Three steps:

1. **Invalidate.**  Jupyter Book's execution cache re-runs a notebook only
   when its own code cells change, so an edit to the shared packages
   (``course``, the reference labs) would leave stale numbers on the page.
   Everything a chapter imports or depends on is hashed, and the cache is
   emptied when the hash has moved.
2. **Execute, in parallel.**  Every notebook page the cache cannot answer is
   executed by the same function myst-nb uses (jupyter-cache's
   ``single_nb_execution``), ``--jobs`` at a time (one per core by default),
   longest first, and stored in the cache under the same key myst-nb looks
   up.  A notebook that fails here is left to step 3, which runs it again
   and reports the failure as the build always has.
3. **Build.**  ``jb build`` with ``-W -n --keep-going``: every page now comes
   from the cache, and any warning (a failing cell, stderr in a cell's
   output, a missing glue key, an unexplained ledger disagreement or a claim
   that does not hold) fails the build.

Execution times are written to ``_build/execution.json`` for ``bench/``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import yaml

from course.paths import BUILD, HTML, LEDGER_DIR, ROOT

# Everything whose change can alter an executed number or figure.
DEPENDENCIES = ("course", "labsolutions", "drills", "requirements.lock", "_config.yml")
CACHE = BUILD / ".jupyter_cache"
TIMES = BUILD / "execution.json"
# The page sources the cache answered last time; when none has changed (and the cache
# is still there) the executor is skipped without even importing jupyter-cache.
SOURCES = BUILD / ".executed-sources.json"
#: ``jb`` itself, after ``course.book`` (which spares jsonschema the 2 s import of an IRI
#: grammar it never uses here: see ``course/book/__init__.py``)
JB = (sys.executable, "-c", "import sys, course.book; from jupyter_book.cli.main import main; "
      "sys.argv[0] = 'jb'; sys.exit(main())")
# What the chapters' kernels inherit: a headless backend, a fixed hash seed and
# one BLAS thread per kernel (the kernels already run side by side).
KERNEL_ENV = {"MPLBACKEND": "Agg", "PYTHONHASHSEED": "0", "OMP_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def code_hash(root: Path = ROOT) -> str:
    """SHA-256 over the path and bytes of every file a chapter's numbers depend on."""
    digest = hashlib.sha256()
    for name in DEPENDENCIES:
        path = root / name
        if not path.exists():
            continue
        files = [path] if path.is_file() else sorted(
            p for p in path.rglob("*") if p.is_file() and p.suffix in (".py", ".json", ".txt")
            and "__pycache__" not in p.parts)
        for f in files:
            digest.update(str(f.relative_to(root)).encode())
            digest.update(f.read_bytes())
    return digest.hexdigest()


def invalidate_stale_cache(root: Path = ROOT, build: Path = BUILD) -> bool:
    """Empty the execution cache if the shared code changed; True if it did."""
    stamp = build / ".code-hash"
    current = code_hash(root)
    stale = not stamp.exists() or stamp.read_text().strip() != current
    if stale:
        # Sphinx keeps its own record of which pages are up to date (.doctrees);
        # a page whose source did not change is not re-read, so its notebook is
        # not re-executed.  Forget all three, or the stale numbers survive.
        for name in (".jupyter_cache", ".doctrees", "jupyter_execute", "ledger",
                     ".executed-sources.json"):
            path = build / name
            path.unlink() if path.is_file() else shutil.rmtree(path, ignore_errors=True)
    build.mkdir(exist_ok=True)
    stamp.write_text(current + "\n")
    return stale


# ------------------------------------------------------------ step 2: execute
def toc_documents(root: Path = ROOT) -> list[Path]:
    """The source files of every page in ``_toc.yml``, in reading order."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(items):
        for item in items or []:
            if "file" in item:
                files.append(item["file"])
            walk(item.get("sections"))
            walk(item.get("chapters"))
    for part in toc.get("parts", []):
        walk(part.get("chapters"))
    walk(toc.get("chapters"))
    return [root / f"{f}.md" for f in files if (root / f"{f}.md").exists()]


def is_notebook_page(text: str) -> bool:
    """myst-nb's test for a MyST notebook (``file_format: mystnb``, or a jupytext
    header with ``format_name: myst``), without importing nbformat for it."""
    lines = text.splitlines()
    if not lines or not lines[0].startswith("---"):
        return False
    top = []
    for line in lines[1:]:
        if line.startswith(("---", "...")):
            break
        top.append(line)
    try:
        meta = yaml.safe_load("\n".join(top))
    except yaml.YAMLError:
        return False
    if not isinstance(meta, dict):
        return False
    if meta.get("file_format") == "mystnb":
        return True
    fmt = ((meta.get("jupytext") or {}).get("text_representation") or {}).get("format_name")
    return fmt == "myst"


def notebook_pages(root: Path = ROOT) -> list[Path]:
    """The pages myst-nb treats as notebooks (MyST Markdown with a jupytext header)."""
    return [p for p in toc_documents(root) if is_notebook_page(p.read_text())]


def read_notebook(path: Path):
    """The notebook exactly as myst-nb reads the page (so the cache keys agree)."""
    from myst_nb.core.read import read_myst_markdown_notebook
    from myst_parser.config.main import MdParserConfig

    return read_myst_markdown_notebook(path.read_text(), config=MdParserConfig(),
                                       add_source_map=True, path=str(path))


def _execute(path: str, timeout: int) -> tuple[str, object, float, str | None]:
    """Worker: execute one notebook page as myst-nb would (cwd = its folder)."""
    from jupyter_cache.executors.utils import single_nb_execution

    nb = read_notebook(Path(path))
    result = single_nb_execution(nb, cwd=str(Path(path).parent), timeout=timeout,
                                 allow_errors=False, meta_override=True)
    return path, nb, result.time, result.exc_string


def execute_pages(pages: list[Path], jobs: int, timeout: int = 600,
                  cache_path: Path = CACHE, sources_path: Path | None = None) -> dict[str, float]:
    """Execute the pages the cache cannot answer, ``jobs`` at a time; cache the results.

    Returns the execution time of every page executed here, in seconds.
    """
    sources_path = sources_path or SOURCES
    sources = {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in pages}
    if (cache_path.exists() and sources_path.exists()
            and json.loads(sources_path.read_text()) == sources):
        return {}                      # nothing changed since every page was last executed
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_path))
    todo, known = [], {}
    for page in pages:
        try:
            record = cache.match_cache_notebook(read_notebook(page))
        except KeyError:
            todo.append(page)
        else:
            known[str(page)] = record.data.get("execution_seconds") or 0.0
    if not todo:
        sources_path.write_text(json.dumps(sources, indent=1, sort_keys=True) + "\n")
        return {}
    previous = json.loads(TIMES.read_text()) if TIMES.exists() else {}
    todo.sort(key=lambda p: previous.get(_rel(p), p.stat().st_size / 1e4),
              reverse=True)                                   # longest first
    print(f"[book] executing {len(todo)} notebook(s) on {jobs} worker(s)", flush=True)
    os.environ.update(KERNEL_ENV)
    times = {}
    with ProcessPoolExecutor(max_workers=max(1, min(jobs, len(todo)))) as pool:
        futures = [pool.submit(_execute, str(p), timeout) for p in todo]
        for fut in as_completed(futures):
            path, nb, seconds, error = fut.result()
            rel = _rel(Path(path))
            if error:
                # leave it uncached: the Sphinx pass runs it again and reports it
                print(f"[book] {rel} FAILED after {seconds:.1f} s (reported below)", flush=True)
                continue
            bundle = CacheBundleIn(nb, path, data={"execution_seconds": seconds})
            cache.cache_notebook_bundle(bundle, check_validity=False, overwrite=True)
            times[rel] = seconds
            print(f"[book] {rel} executed in {seconds:.1f} s", flush=True)
    if len(times) == len(todo):                   # every page is in the cache now
        sources_path.write_text(json.dumps(sources, indent=1, sort_keys=True) + "\n")
    return times


def _rel(path: Path) -> str:
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def _default_jobs() -> int:
    return int(os.environ.get("COURSE_BOOK_JOBS") or min(2, os.cpu_count() or 1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", action="store_true", help="empty the execution cache first")
    ap.add_argument("--jobs", type=int, default=_default_jobs(),
                    help="notebooks executed at once (default: one per core, at most 2; "
                         "COURSE_BOOK_JOBS overrides)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.force:
        shutil.rmtree(CACHE, ignore_errors=True)
    stale = invalidate_stale_cache()
    print("[book] shared code " + ("changed: execution cache emptied" if stale
                                   else "unchanged: cache kept"))
    times = execute_pages(notebook_pages(), args.jobs)
    if times:
        recorded = json.loads(TIMES.read_text()) if TIMES.exists() else {}
        TIMES.write_text(json.dumps(recorded | times, indent=1, sort_keys=True) + "\n")
    t1 = time.perf_counter()
    env = dict(os.environ, **KERNEL_ENV)
    jb = [*JB, "build", str(ROOT), "--builder", "html", "-W", "-n", "--keep-going"]
    proc = subprocess.run(jb, cwd=ROOT, env=env)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        # a failed build must not leave a cache stamp that hides the failure next time
        (BUILD / ".code-hash").unlink(missing_ok=True)
        print(f"[book] FAILED after {elapsed:.1f} s; reports in {BUILD / 'html' / 'reports'}",
              file=sys.stderr)
        return proc.returncode
    print(f"[book] built in {elapsed:.1f} s (execution {t1 - t0:.1f} s, "
          f"Sphinx {elapsed - (t1 - t0):.1f} s)")
    print(f"[book] open {HTML / 'index.html'}")
    print(f"[book] ledgers in {LEDGER_DIR}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
