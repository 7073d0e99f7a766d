"""examples/reproduce/xi_location_scan.py: ξ of a family refitted at given Weibull locations."""
import csv
import importlib.util
import math
import subprocess
import sys

import numpy as np

from conftest import example

SCRIPT = example("reproduce", "xi_location_scan.py")
spec = importlib.util.spec_from_file_location("xi_location_scan", SCRIPT)
scan_module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(scan_module)


def write_family(tmp_path, xi, alpha, location, c=1.0, h=4.0, se=0.01, n=4000, seed=3):
    """Tables of a synthetic family: means exactly on the finite-size law, Weibull samples of
    shape alpha above the location (the script takes α from the samples, the means from
    effective_size.csv)."""
    rng = np.random.default_rng(seed)
    widths = [2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    with open(tmp_path / "effective_size.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["gamma", "b", "width", "h_eff", "mean_theta_f", "theta_f_se"])
        for W in widths:
            weff = W * (1 - math.exp(-W / xi))
            w.writerow([0.25, 4, W, h, location + c * (weff * h) ** (-1 / alpha), se])
    with open(tmp_path / "runs.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["protocol", "gamma", "b", "width", "theta_failure"])
        for W in widths:
            for z in rng.weibull(alpha, n):
                w.writerow(["B", 0.25, 4, W, location + 0.3 * z])
        w.writerow(["A", 0.25, 4, 2.0, ""])  # other protocols are not samples
    return widths


def test_weibull_shape_recovers_the_shape_of_a_large_sample():
    z = np.random.default_rng(1).weibull(2.5, 20000) * 0.7
    assert abs(scan_module.weibull_shape(z) - 2.5) < 0.05


def test_recovers_xi_at_the_true_location_and_is_refused_above_a_sample(tmp_path):
    write_family(tmp_path, xi=3.0, alpha=3.0, location=0.2)
    sizes, samples = scan_module.read_family(tmp_path, 0.25, 4.0)
    assert len(sizes) == 6 and all(len(v) == 4000 for v in samples.values())
    r = scan_module.scan(sizes, samples, 0.2)
    assert abs(r["alpha"] - 3.0) < 0.1
    assert abs(r["xi_best"] - 3.0) < 0.3, r
    assert r["lo"] is not None and r["hi"] is not None and r["lo"] < 3.0 < r["hi"], r
    above = scan_module.scan(sizes, samples, 0.21)  # above the lowest sample
    assert "not above the location" in above["note"]


def test_xi_far_below_every_width_is_an_upper_bound(tmp_path):
    write_family(tmp_path, xi=0.01, alpha=3.0, location=0.2)
    sizes, samples = scan_module.read_family(tmp_path, 0.25, 4.0)
    r = scan_module.scan(sizes, samples, 0.2)
    assert r["lo"] is None and r["hi"] is not None and r["hi"] < 2.0, r


def test_command_line_prints_a_row_per_location_and_refuses_a_missing_table(tmp_path):
    write_family(tmp_path, xi=3.0, alpha=3.0, location=0.2)
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path), "--gamma", "0.25",
                        "--locations", "0.1,0.2,0.5"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = [line for line in p.stdout.splitlines() if line.startswith("| 0.")]
    assert len(rows) == 3 and "not above the location" in rows[2], p.stdout
    (tmp_path / "runs.csv").unlink()
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path), "--gamma", "0.25",
                        "--locations", "0.2"], capture_output=True, text=True)
    assert p.returncode != 0 and "runs.csv not found" in p.stderr
