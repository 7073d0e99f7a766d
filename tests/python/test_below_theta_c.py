"""examples/reproduce/below_theta_c.py on made-up tables of known content."""
import csv
import os
import subprocess
import sys

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(SOURCE, "examples", "reproduce", "below_theta_c.py")


def write(path, columns, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def test_counts_first_mobilisations_below_theta_c_and_its_interval_per_width(tmp_path):
    write(tmp_path / "boundaries.csv", ["system", "gamma", "b", "quantity", "value", "ci_lo", "ci_hi"],
          [{"system": "G0.1_b4_n200_W25", "gamma": "0.1", "b": "4", "quantity": "theta_c",
            "value": "0.225", "ci_lo": "0.2", "ci_hi": "0.25"},
           {"system": "G0.5_b4_n200_W25", "gamma": "0.5", "b": "4", "quantity": "theta_0",
            "value": "0.3", "ci_lo": "0.2", "ci_hi": "0.4"}])
    runs = []
    # W = 6.25: one below Θ_c's interval (0.19), one inside it below Θ_c (0.21), one above, one
    # that never mobilised; W = 50: none below; Γ = 0.5 has no Θ_c and is left out.
    for w, n, firsts in [(6.25, 50, ["0.19", "0.21", "0.3", ""]), (50, 400, ["0.3", "0.31"])]:
        runs += [{"protocol": "B", "gamma": "0.1", "b": "4", "width": w, "n": n,
                  "theta_first_mobile": t} for t in firsts]
    runs.append({"protocol": "A", "gamma": "0.1", "b": "4", "width": 25, "n": 200,
                 "theta_first_mobile": ""})
    runs.append({"protocol": "B", "gamma": "0.5", "b": "4", "width": 25, "n": 200,
                 "theta_first_mobile": "0.1"})
    write(tmp_path / "runs.csv", ["protocol", "gamma", "b", "width", "n", "theta_first_mobile"],
          runs)
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = [[c.strip() for c in line.split("|")[1:-1]] for line in p.stdout.splitlines()[2:]]
    assert rows == [["0.1", "4", "6.25", "50", "0.225 [0.2, 0.25]", "4", "3", "1", "2", "0.19"],
                    ["0.1", "4", "50", "400", "0.225 [0.2, 0.25]", "2", "2", "0", "0", "0.3"]]


def test_a_missing_table_is_exit_2(tmp_path):
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2 and "cannot read" in p.stderr
