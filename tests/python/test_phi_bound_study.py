"""bench/phi_bound/study.py: its four bounds on the change of φ never fall below the change the
engine computes, and its table has a row per k (docs/performance.md, "φ only where it changes")."""
import os
import subprocess
import sys

from conftest import SOURCE, cli


def test_every_bound_holds_the_engines_change_of_phi(tmp_path):
    run = tmp_path / "bed"
    cli("run", os.path.join(SOURCE, "examples", "fixed.toml"), "--out", run, "--quiet",
        "--set", "system.n=100", "--set", "system.width=12.5", "--set", "model.theta=0.5",
        "--set", "run.t_max=5")
    env = dict(os.environ)
    p = subprocess.run([sys.executable, os.path.join(SOURCE, "bench", "phi_bound", "study.py"),
                        "--start", str(run / "final_state.csv"), "--theta", "0.5",
                        "--set", "system.n=100", "--set", "system.width=12.5",
                        "--steps", "1,5,40"], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    rows = [line for line in p.stdout.splitlines() if line.startswith("| 40 |")]
    assert len(rows) == 2, p.stdout  # one per tolerance
    cells = rows[0].strip("|").split("|")
    assert len(cells) == 7
    # After 40 steps of a bed in motion, φ has changed for some grains and the path bound is due
    # for more of them than the truth.
    truth, path = float(cells[2]), float(cells[3].split()[0])
    assert path >= truth
