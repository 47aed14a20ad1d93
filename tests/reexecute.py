"""Executing a chapter again, in a fresh process, and reading the ledger it publishes.

Shared by the determinism tests of every chapter (``tests/book/test_determinism.py``,
``tests/chapters/test_ch4_determinism.py``): :func:`job` is the background
:class:`~background.Job` that executes the chapter's source with nbclient,
:func:`ledger` reads the ledger back from what it printed, and
:func:`changed` lists the non-measured numbers that differ from the build's.
"""

from __future__ import annotations

import ast
import json
import os
import sys
from pathlib import Path

from background import Command, Finished, Job

from course.paths import ROOT

# Executes the notebook and prints the ledger's glued JSON (the last line of its output).
RUNNER = r"""
import sys, jupytext, nbclient
nb = jupytext.read(sys.argv[1])
nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                        resources={"metadata": {"path": sys.argv[2]}}).execute()
for cell in nb.cells:
    for out in cell.get("outputs", []):
        if out.get("metadata", {}).get("scrapbook", {}).get("name") == "__ledger__":
            print(out["data"]["application/papermill.record/text/plain"])
"""


def job(docname: str, weight: float, **env_extra: str) -> Job:
    """The background job that executes ``book/<docname>.md`` once more (``env_extra``:
    more environment variables for the kernel's process)."""
    src = ROOT / "book" / f"{docname}.md"

    def prepare(scratch: Path) -> Command:
        env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
                   **env_extra)
        return Command([sys.executable, "-c", RUNNER, str(src), str(src.parent)], cwd=ROOT,
                       env=env)

    return Job(f"re-execute {docname}", prepare, weight=weight)


def ledger(done: Finished) -> dict:
    """The ledger the second execution published."""
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(ast.literal_eval(done.stdout.strip().splitlines()[-1]))


def changed(first: dict, again: dict) -> list[str]:
    """Keys of the non-measured entries whose computed values differ; the key sets must agree."""
    a = {e["key"]: e for e in first["entries"]}
    b = {e["key"]: e for e in again["entries"]}
    assert a.keys() == b.keys(), f"keys differ: {sorted(a.keys() ^ b.keys())}"
    return [k for k, e in a.items()
            if e["status"] != "measured" and e["computed"] != b[k]["computed"]]
