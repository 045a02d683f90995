"""examples/ executed as a user runs them: the paper notebook in a real kernel (its table equal
to `esaa paper`'s, its figure written) and the Dask sweep script (2 cases x 5 seeds on a local
cluster of worker processes, resumed by identity when run again)."""

import subprocess
import sys
from pathlib import Path

import nbformat
import pandas as pd
from nbclient import NotebookClient

from conftest import ROOT, untimed_json

EXAMPLES = ROOT / "examples"


def test_the_paper_notebook_reproduces_esaa_paper(tmp_path, esaa):
    nb = nbformat.read(EXAMPLES / "paper.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                      for o in c.outputs)
    for case in range(1, 6):
        assert f"paper-case{case}" in printed
    assert (tmp_path / "figure11.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    subprocess.run([esaa, "paper", "--out", tmp_path / "cli"], check=True, capture_output=True)
    mine = untimed_json(tmp_path / "paper" / "summary.json")
    assert mine == untimed_json(tmp_path / "cli" / "summary.json")


def test_the_dask_sweep_example_runs_and_resumes(tmp_path):
    script = [sys.executable, EXAMPLES / "dask_sweep.py", tmp_path / "out"]
    first = subprocess.run(script, check=True, capture_output=True, text=True, cwd=tmp_path)
    assert "10 runs made, 0 kept from before" in first.stdout, first.stdout + first.stderr
    table = pd.read_csv(tmp_path / "out" / "sweep.csv")
    assert len(table) == 10 and set(table["status"]) == {"done"}
    assert sorted(set(table["selection.mode"])) == ["full", "switching"]
    again = subprocess.run(script, check=True, capture_output=True, text=True, cwd=tmp_path)
    assert "0 runs made, 10 kept from before" in again.stdout, again.stdout + again.stderr
