"""Executing Chapter 4 again gives every number bit for bit (its ensembles are seeded)."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import pytest

from course.paths import ROOT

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


@pytest.mark.slow
@pytest.mark.book
def test_re_executing_chapter_4_reproduces_its_ledger(ledgers):
    first = {e["key"]: e for e in ledgers["ch4"]["entries"]}
    src = ROOT / "book" / "ch4_fitting_bench.md"
    proc = subprocess.run([sys.executable, "-c", RUNNER, str(src), str(src.parent)],
                          capture_output=True, text=True, cwd=ROOT, check=True,
                          env=dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1",
                                   OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0"))
    again = json.loads(ast.literal_eval(proc.stdout.strip().splitlines()[-1]))
    second = {e["key"]: e for e in again["entries"]}
    assert first.keys() == second.keys()
    differ = [k for k, e in first.items()
              if e["status"] != "measured" and e["computed"] != second[k]["computed"]]
    assert not differ, f"values that changed between executions: {differ}"
