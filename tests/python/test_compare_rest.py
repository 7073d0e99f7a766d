"""examples/factors/compare_rest.py, the factor study under two tests of rest (docs/factors.md,
"The rest test"), on tables of known content: block − step by interval arithmetic for Θ_c and
Θ_0, the mean Θ_f paired by bed, "no value" where either table has none, and refusals."""
import subprocess
import sys

from conftest import example, write_csv
from test_factors import B_COLS, P_COLS, R_COLS, BASE, boundary

SCRIPT = example("factors", "compare_rest.py")


def tables(path, theta_c, theta_f, seeds=(0, 1, 2, 3, 4), never_failed=0):
    """Tables of the model's arm: Θ_c ± 0.025, Θ_0 = 0.30 [0.25, 0.35], Θ_f per seed."""
    path.mkdir()
    write_csv(path / "boundaries.csv", B_COLS,
              [boundary("", "theta_c", theta_c, theta_c - 0.025, theta_c + 0.025),
               boundary("", "theta_0", 0.30, 0.25, 0.35)])
    write_csv(path / "power_laws.csv", P_COLS, [])
    runs = []
    for k, (seed, th) in enumerate(zip(seeds, theta_f)):
        failed = k >= never_failed
        runs.append({"id": f"m{seed}", "role": "onset", "status": "failed" if failed else "t_max",
                     "gamma": 0.25, "seed": seed, "theta_failure": th if failed else "",
                     "system": BASE})
    write_csv(path / "runs.csv", R_COLS, runs)
    return path


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True,
                          text=True)


def rows_of(text):
    out = {}
    for line in text.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        out[cells[2]] = cells
    return out


STEP_F = [0.50, 0.52, 0.48, 0.51, 0.49]


def test_block_minus_step_by_interval_and_paired(tmp_path):
    step = tables(tmp_path / "step", 0.40, STEP_F)
    block = tables(tmp_path / "block", 0.46, [t + 0.02 + 0.001 * k for k, t in enumerate(STEP_F)])
    r = run(step, block)
    assert r.returncode == 0, r.stderr
    rows = rows_of(r.stdout)
    assert rows["Θ_c (bracket)"][5] == "0.060 [0.010, 0.110]"  # [0.435 - 0.425, 0.485 - 0.375]
    assert rows["Θ_c (bracket)"][6] == "raises it"
    assert rows["Θ_0"][5] == "0.000 [-0.100, 0.100]"
    # Paired: differences 0.020 ... 0.024, mean 0.022, sd 0.00158, t(4) 2.776 / sqrt(5).
    assert rows["mean Θ_f"][5] == "0.022 [0.020, 0.024]"
    assert rows["mean Θ_f"][6] == "raises it"


def test_a_censored_side_gives_no_value(tmp_path):
    step = tables(tmp_path / "step", 0.40, STEP_F)
    block = tables(tmp_path / "block", 0.40, STEP_F, never_failed=2)
    r = run(step, block)
    assert r.returncode == 0, r.stderr
    assert rows_of(r.stdout)["mean Θ_f"][6] == "no value: block: 2 of 5 ramps never failed (censored)"


def test_refusals(tmp_path):
    step = tables(tmp_path / "step", 0.40, STEP_F)
    other = tables(tmp_path / "other", 0.40, STEP_F, seeds=(5, 6, 7, 8, 9))
    r = run(step, other)
    assert r.returncode == 2 and "other seeds" in r.stderr
    r = run(step, tmp_path / "missing")
    assert r.returncode == 2 and "missing table" in r.stderr
    out = tmp_path / "table.md"
    out.write_text("kept\n")
    r = run(step, step, "--out", out)
    assert r.returncode == 2 and "not overwritten" in r.stderr
    assert out.read_text() == "kept\n"
    r = run(step, step, "--labels", "T = 2", "T = 4")
    assert r.returncode == 0 and r.stdout.startswith("| Γ | arm | quantity | T = 2 | T = 4 |")
    onset_only = tables(tmp_path / "onset_only", 0.40, STEP_F)
    # Protocol B alone: no Θ_c.
    write_csv(onset_only / "boundaries.csv", B_COLS, [boundary("", "theta_0", 0.30, 0.25, 0.35)])
    r = run(step, onset_only)
    assert r.returncode == 0 and set(rows_of(r.stdout)) == {"Θ_0", "mean Θ_f"}
    r = run(step, step, "--arms", "friction")
    assert r.returncode == 2 and "share no system" in r.stderr
