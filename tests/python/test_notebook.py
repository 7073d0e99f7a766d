"""examples/notebooks/walkthrough.ipynb runs end to end on a small bed: its code cells, in order,
as one script (SHIELDS_NOTEBOOK_QUICK=1, matplotlib's Agg backend; no Jupyter needed)."""
import json
import os
import subprocess
import sys

from conftest import SOURCE

NOTEBOOK = os.path.join(SOURCE, "examples", "notebooks", "walkthrough.ipynb")


def code_cells(path):
    with open(path) as f:
        nb = json.load(f)
    assert nb["nbformat"] == 4
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def test_walkthrough_runs(tmp_path):
    cells = code_cells(NOTEBOOK)
    assert len(cells) >= 8
    script = tmp_path / "walkthrough.py"
    script.write_text("\n\n".join(cells) + "\n")
    env = dict(os.environ, SHIELDS_NOTEBOOK_QUICK="1", MPLBACKEND="Agg",
               SHIELDS_NOTEBOOK_DIR=str(tmp_path / "work"))
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-4000:]
    work = tmp_path / "work"
    for d in ("settle", "onset"):
        assert (work / d / "summary.json").exists(), d
    assert (work / "phase" / "catalog.sqlite").exists()
    assert any(f.endswith(".csv") for f in os.listdir(work / "tables"))
