"""examples/phi_tolerance/compare.py: its KS test against scipy's, and the table of two made-up
analyses of known pairing."""
import csv
import importlib.util
import os
import random
import subprocess
import sys

import pytest

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(SOURCE, "examples", "phi_tolerance", "compare.py")
COLUMNS = ["sweep", "id", "step", "protocol", "status", "gamma", "b", "n", "width", "theta",
           "t_stop", "theta_failure", "mobilization_time"]


def load():
    spec = importlib.util.spec_from_file_location("phi_tolerance_compare", SCRIPT)
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_ks_matches_scipys_asymptotic_test():
    stats = pytest.importorskip("scipy.stats")
    m = load()
    rng = random.Random(7)
    for shift in (0.0, 0.3, 1.0):
        a = [rng.gauss(0, 1) for _ in range(100)]
        b = [rng.gauss(shift, 1) for _ in range(80)]
        d, p = m.ks_two_sample(a, b)
        ref = stats.ks_2samp(a, b, method="asymp")
        assert d == pytest.approx(ref.statistic, abs=1e-12)
        # Stephens' corrected series against scipy's exact-limit distribution: close, not equal.
        assert p == pytest.approx(ref.pvalue, abs=0.03)


def write(dirpath, rows, boundary):
    os.makedirs(dirpath, exist_ok=True)
    with open(os.path.join(dirpath, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(dirpath, "boundaries.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["system", "quantity", "value", "ci_lo", "ci_hi", "method"])
        w.writerow(["G0.25_b4_n200_W20", "theta_c", *boundary, "gap_midpoint"])


def test_table_of_two_arms_of_known_pairing(tmp_path):
    base = {"sweep": "s", "gamma": "0.25", "b": "4", "n": "200", "width": "20"}
    exact, tol = [], []
    for k in range(10):  # Θ_f shifted by exactly +0.002 in every pair
        r = dict(base, id=f"p-r{k}-onset", step="onset", protocol="B", status="failed")
        exact.append(dict(r, theta_failure=0.40 + 0.01 * k, mobilization_time=30.0))
        tol.append(dict(r, theta_failure=0.402 + 0.01 * k, mobilization_time=30.0))
    for k, th in enumerate([0.3, 0.3, 0.5, 0.5]):  # one Θ = 0.5 run stops only in one arm
        r = dict(base, id=f"q{k}-r0-A", step="A", protocol="A", theta=th)
        exact.append(dict(r, status="stopped" if th < 0.4 or k == 2 else "t_max", t_stop=50.0 + k))
        tol.append(dict(r, status="stopped" if th < 0.4 else "t_max", t_stop=50.0 + k))
    write(tmp_path / "e", exact, ["0.4", "0.3", "0.5"])
    write(tmp_path / "t", tol, ["0.4", "0.3", "0.5"])
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path / "e"), str(tmp_path / "t"),
                        "--tolerance", "0.001"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    theta_f = next(l for l in lines if l.startswith("| B: Θ_f"))
    cells = [c.strip() for c in theta_f.split("|")[1:-1]]
    assert cells[1] == "10"
    assert cells[4].startswith("+0.0020 [+0.0020, +0.0020] yes")
    ts = next(l for l in lines if l.startswith("| A: t_s"))
    assert [c.strip() for c in ts.split("|")[1:-1]][1] == "2"  # stopped in both: the Θ = 0.3 pair
    assert "| 0.5 | 2 | 1 | 0 | 1 |" in lines
    assert any(l.startswith("Θ_c exact: G0.25_b4_n200_W20: 0.4 [0.3, 0.5]") for l in lines)


def test_refuses_tables_without_common_runs(tmp_path):
    write(tmp_path / "e", [{"id": "a", "protocol": "B"}], ["", "", ""])
    write(tmp_path / "t", [{"id": "b", "protocol": "B"}], ["", "", ""])
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path / "e"), str(tmp_path / "t")],
                       capture_output=True, text=True)
    assert p.returncode != 0 and "share no run ids" in p.stderr
