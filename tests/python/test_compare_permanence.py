"""examples/protocol_b/compare_permanence.py on two made-up runs.csv files of known pairing."""
import csv
import os
import subprocess
import sys

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(SOURCE, "examples", "protocol_b", "compare_permanence.py")
COLUMNS = ["sweep", "id", "step", "protocol", "status", "gamma", "b", "n", "width",
           "theta_failure", "mobilization_time"]


def write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def test_pairs_by_id_and_counts_the_beds_that_came_back_to_rest(tmp_path):
    base = {"sweep": "s", "step": "onset", "protocol": "B", "status": "failed", "gamma": "0.25",
            "b": "4", "n": "200", "width": "25"}
    early = [dict(base, id=f"r{k}", theta_failure=0.40, mobilization_time=20.0) for k in range(4)]
    # Beds 0 and 1 came back to rest and failed later (higher Θ_f); t_m doubles everywhere.
    horizon = [dict(base, id=f"r{k}", theta_failure=0.40 + (0.02 if k < 2 else 0.0),
                    mobilization_time=40.0) for k in range(4)]
    horizon.append(dict(base, id="other", theta_failure=0.9, mobilization_time=1.0))  # unpaired
    write(tmp_path / "e.csv", early)
    write(tmp_path / "h.csv", horizon)
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path / "e.csv"), str(tmp_path / "h.csv"),
                        "--theta-c", "0.405"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    row = p.stdout.strip().splitlines()[-1].split("|")
    cells = [c.strip() for c in row[1:-1]]
    assert cells[0] == "G0.25 W25 N200"
    assert cells[1:5] == ["4", "4", "4", "2"]          # beds, failed, failed, came back to rest
    assert cells[5] == "0.4000" and cells[6] == "0.4100"
    assert cells[7].startswith("+0.0100")
    assert cells[8] == "4 / 2"                          # Θ_f below Θ_c before and after
    assert cells[9:] == ["20", "40", "2"]
