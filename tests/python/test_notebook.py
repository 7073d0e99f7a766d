"""examples/notebooks/walkthrough.ipynb runs end to end on a small bed: its code cells, in order,
as one script (SHIELDS_NOTEBOOK_QUICK=1, matplotlib's Agg backend; no Jupyter needed), in the
notebook's own folder as Jupyter runs it, finding the module of the build tree without PYTHONPATH
when the build tree lies in the source tree, and writing nothing there."""
import json
import os
import subprocess
import sys

from conftest import SOURCE

NOTEBOOK = os.path.join(SOURCE, "examples", "notebooks", "walkthrough.ipynb")
BUILD = os.environ.get("SHIELDS_BUILD_DIR", os.path.join(SOURCE, "build"))


def code_cells(path):
    with open(path) as f:
        nb = json.load(f)
    assert nb["nbformat"] == 4
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def listing(folder):
    return sorted(os.listdir(folder))


def test_walkthrough_runs_in_its_folder_and_writes_only_to_a_temporary_directory(tmp_path):
    cells = code_cells(NOTEBOOK)
    assert len(cells) >= 8
    script = tmp_path / "walkthrough.py"
    script.write_text("\n\n".join(cells) + "\n")
    folder = os.path.dirname(NOTEBOOK)
    before = listing(folder)
    env = dict(os.environ, SHIELDS_NOTEBOOK_QUICK="1", MPLBACKEND="Agg", TMPDIR=str(tmp_path))
    env.pop("SHIELDS_NOTEBOOK_DIR", None)
    in_source = os.path.commonpath([os.path.abspath(BUILD), os.path.abspath(SOURCE)]) == \
        os.path.abspath(SOURCE)
    if in_source:  # the notebook finds build/python by itself
        env.pop("PYTHONPATH", None)
    p = subprocess.run([sys.executable, str(script)], cwd=folder, env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-4000:]
    assert listing(folder) == before, "the notebook wrote into examples/notebooks"
    work = [tmp_path / d for d in os.listdir(tmp_path) if d.startswith("shields_walkthrough_")]
    assert len(work) == 1, os.listdir(tmp_path)
    work = work[0]
    for d in ("settle", "onset"):
        assert (work / d / "summary.json").exists(), d
    assert (work / "phase" / "catalog.sqlite").exists()
    assert any(f.endswith(".csv") for f in os.listdir(work / "tables"))


def test_no_cell_shows_a_matplotlib_object():
    # Jupyter shows the value of a cell's last expression: a cell that ends in a plotting call
    # (ax.legend(), ax.set_title(...)) would print "<matplotlib.legend.Legend at 0x…>" unless the
    # line ends with ';'.
    for cell in code_cells(NOTEBOOK):
        last = cell.rstrip().splitlines()[-1]
        if last.split(".")[0] in ("ax", "a", "b", "fig", "plt") and "(" in last:
            assert last.endswith(";"), last


def test_a_copy_elsewhere_finds_the_module_its_documented_way_or_says_how(tmp_path):
    # Outside the repository there is no build tree above: the first cell names the variable to
    # set, and with SHIELDS_BUILD_DIR set it imports the build tree's module.
    first = tmp_path / "first_cell.py"
    first.write_text(code_cells(NOTEBOOK)[0] + "\n")
    env = dict(os.environ, MPLBACKEND="Agg", TMPDIR=str(tmp_path))
    for k in ("PYTHONPATH", "SHIELDS_BUILD_DIR", "SHIELDS_NOTEBOOK_DIR"):
        env.pop(k, None)
    p = subprocess.run([sys.executable, str(first)], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode != 0
    assert "SHIELDS_BUILD_DIR=" in p.stderr, p.stderr[-2000:]
    env["SHIELDS_BUILD_DIR"] = os.path.abspath(BUILD)
    p = subprocess.run([sys.executable, str(first)], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.startswith("shields "), p.stdout
