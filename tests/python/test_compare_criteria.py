"""examples/mobility/compare_criteria.py on two made-up analysis folders of known pairing."""
import csv
import os
import subprocess
import sys

from conftest import write_csv

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(SOURCE, "examples", "mobility", "compare_criteria.py")
RUNS = ["id", "protocol", "system", "gamma", "width", "n", "seed", "theta_first_mobile"]
BOUNDS = ["system", "width", "quantity", "value", "ci_lo", "ci_hi", "method"]


def side(folder, firsts_w12, firsts_w50, theta_0_w50, family):
    folder.mkdir()
    runs = []
    for w, n, firsts in [(12.5, 100, firsts_w12), (50, 400, firsts_w50)]:
        system = f"G0.25_b4_n{n}_W{w:g}"
        runs += [{"id": f"{system}-r{k}", "protocol": "B", "system": system, "gamma": "0.25",
                  "width": w, "n": n, "seed": str(100 + k), "theta_first_mobile": t}
                 for k, t in enumerate(firsts)]
    runs.append({"id": "settle", "protocol": "A", "system": "G0.25_b4_n100_W12.5",
                 "gamma": "0.25", "width": 12.5, "n": 100, "seed": "1"})
    write_csv(folder / "runs.csv", RUNS, runs)
    write_csv(folder / "boundaries.csv", BOUNDS, [
        {"system": "G0.25_b4_n400_W50", "width": 50, "quantity": "theta_0",
         "value": theta_0_w50[0], "ci_lo": theta_0_w50[1], "ci_hi": theta_0_w50[2],
         "method": "quantile_0.25"},
        dict(family, system="G0.25_b4", width="", quantity="theta_0_family")])


def cells(line):
    return [c.strip() for c in line.split("|")[1:-1]]


def test_pairs_by_id_and_reports_the_local_criterion_lower_in_the_wide_bed(tmp_path):
    # W = 12.5 is one window: the same first Θ; at W = 50 the local criterion mobilises beds
    # 0 and 1 lower (by 0.04 and 0.02), bed 2 the same, and bed 3 not at all under either.
    side(tmp_path / "bed", ["0.3", "0.4"], ["0.44", "0.42", "0.40", ""], ("0.41", "0.40", "0.44"),
         {"value": "0.45", "ci_lo": "0.40", "ci_hi": "0.47", "method": "size_limit_of_means"})
    side(tmp_path / "loc", ["0.3", "0.4"], ["0.40", "0.40", "0.40", ""], ("0.40", "0.39", "0.42"),
         {"value": "", "ci_lo": "0", "ci_hi": "0.42", "method": "size_limit_of_means"})
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path / "bed"), str(tmp_path / "loc")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    w12, w50 = cells(lines[2]), cells(lines[3])
    assert w12[:5] == ["0.25", "12.5", "100", "2", "2 / 2"]
    assert w12[9] == "0 (identical)" and w12[10] == "0"
    assert w50[:5] == ["0.25", "50", "400", "4", "3 / 3"]
    assert w50[5] == "0.410 [0.400, 0.440]" and w50[6] == "0.400 [0.390, 0.420]"
    assert w50[7] == "0.420" and w50[8] == "0.400"
    assert w50[9].startswith("-0.0200 [")            # mean of −0.04, −0.02, 0
    assert w50[10] == "2" and w50[11] == "0.400 / 0.400"
    family = cells(lines[-1])
    assert family == ["G0.25_b4", "0.450 [0.400, 0.470] (size_limit_of_means)",
                      "≤ 0.420, a bound (size_limit_of_means)"]


def test_a_paired_run_with_another_seed_is_exit_2(tmp_path):
    side(tmp_path / "bed", ["0.3"], ["0.4"], ("0.4", "0.3", "0.5"), {"value": "", "method": "x"})
    side(tmp_path / "loc", ["0.3"], ["0.4"], ("0.4", "0.3", "0.5"), {"value": "", "method": "x"})
    rows = list(csv.DictReader(open(tmp_path / "loc" / "runs.csv")))
    rows[0]["seed"] = "999"
    write_csv(tmp_path / "loc" / "runs.csv", RUNS, rows)
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path / "bed"), str(tmp_path / "loc")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "has seed 100 bed-wide and 999 local" in p.stderr


def test_a_missing_table_is_exit_2(tmp_path):
    p = subprocess.run([sys.executable, SCRIPT, str(tmp_path), str(tmp_path)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "cannot read" in p.stderr
