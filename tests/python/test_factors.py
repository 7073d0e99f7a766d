"""python/figures/factors.py, the factor study's table and figure (docs/factors.md), on tables of
known content: the arms found from the system labels, differences by interval arithmetic, the
mean Θ_f paired by seed, the readings, and refusals."""
import csv
import math
import os
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.environ.get("SHIELDS_SOURCE_DIR", "."), "python", "figures", "factors.py")
B_COLS = ["system", "gamma", "b", "n", "width", "density_ratio", "galileo", "quantity", "value",
          "std_error", "ci_lo", "ci_hi", "method", "n_runs", "re_p", "note"]
P_COLS = ["system", "quantity", "critical_kind", "exponent", "exponent_lo", "exponent_hi"]
R_COLS = ["id", "role", "status", "gamma", "seed", "theta_failure", "system"]
BASE = "G0.25_b4_n100_W12.5"


def write(path, cols, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in cols})


def boundary(suffix, quantity, value, lo, hi):
    return {"system": BASE + suffix, "gamma": 0.25, "b": 4, "n": 100, "width": 12.5,
            "quantity": quantity, "value": value, "ci_lo": lo, "ci_hi": hi}


def tables(tmp_path, arms=("", "_mu0.5", "_turb")):
    t = tmp_path / "tables"
    t.mkdir()
    b = [boundary("", "theta_c", 0.40, 0.375, 0.425), boundary("", "theta_0", 0.30, 0.25, 0.35),
         {"system": "G0.25_b4", "gamma": 0.25, "quantity": "regime", "method": "undecided"}]
    if "_mu0.5" in arms:
        b += [boundary("_mu0.5", "theta_c", 0.50, 0.475, 0.525),
              boundary("_mu0.5", "theta_0", 0.31, 0.26, 0.36)]
    if "_turb" in arms:
        b += [boundary("_turb", "theta_c", 0.41, 0.385, 0.435)]
    write(t / "boundaries.csv", B_COLS, b)
    write(t / "power_laws.csv", P_COLS,
          [{"system": BASE, "quantity": "t_stop_excess", "critical_kind": "fitted",
            "exponent": 2.0, "exponent_lo": 1.5, "exponent_hi": 2.5}])
    model = [0.50, 0.52, 0.48, 0.51, 0.49]
    runs = []
    for seed, th in enumerate(model):
        runs.append({"id": f"m{seed}", "role": "onset", "status": "failed", "gamma": 0.25,
                     "seed": seed, "theta_failure": th, "system": BASE})
        if "_mu0.5" in arms:
            runs.append({"id": f"f{seed}", "role": "onset", "status": "failed", "gamma": 0.25,
                         "seed": seed, "theta_failure": th + 0.05 + 0.001 * (seed - 2),
                         "system": BASE + "_mu0.5"})
    write(t / "runs.csv", R_COLS, runs)
    return t


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True,
                          text=True)


def read_rows(path):
    with open(path, newline="") as f:
        return {(r["arm"], r["quantity"]): r for r in csv.DictReader(f)}


def test_differences_intervals_and_readings(tmp_path):
    r = run("--tables", tables(tmp_path), "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    rows = read_rows(tmp_path / "out" / "factors.csv")
    f = rows[("friction", "theta_c")]
    assert float(f["diff"]) == pytest.approx(0.10)
    assert float(f["diff_lo"]) == pytest.approx(0.05) and float(f["diff_hi"]) == pytest.approx(0.15)
    assert f["verdict"] == "raises it"
    t = rows[("fluctuations", "theta_c")]
    assert float(t["diff_lo"]) == pytest.approx(-0.04) and t["verdict"] == "no effect resolved"
    assert rows[("friction", "theta_0")]["verdict"] == "no effect resolved"
    assert rows[("fluctuations", "theta_0")]["verdict"] == "no interval"
    # Paired by seed: the differences are 0.05 + 0.001 (seed - 2), mean 0.05, sd 0.00158.
    d = rows[("friction", "theta_f_mean")]
    half = 2.776 * math.sqrt(2.5e-6) / math.sqrt(5)
    assert float(d["diff"]) == pytest.approx(0.05)
    assert float(d["diff_hi"]) - float(d["diff"]) == pytest.approx(half, rel=1e-6)
    assert d["verdict"] == "raises it"
    m = rows[("model", "theta_f_mean")]
    assert float(m["value"]) == pytest.approx(0.50) and m["verdict"] == ""
    assert (tmp_path / "out" / "factors.png").stat().st_size > 0
    md = (tmp_path / "out" / "factors.md").read_text()
    assert "+ friction" in md and "no effect resolved" in md
    summary = (tmp_path / "out" / "factors_summary.md").read_text().splitlines()
    assert summary[0].startswith("| Θ_c (bracket): Γ | the study's model | + friction − model")
    # Θ_c: the model 0.40 [0.375, 0.425]; friction +0.10 [+0.05, +0.15] raises it; the
    # fluctuations' [−0.04, +0.06] holds 0
    assert summary[2] == ("| 0.25 | 0.400 [0.375, 0.425] | 0.100 [0.050, 0.150] ↑ | "
                          "0.010 [-0.040, 0.060] 0 |")


def test_a_bound_is_printed_as_a_bound_and_its_difference_as_an_interval_only(tmp_path):
    t = tables(tmp_path)
    with open(t / "boundaries.csv", "a", newline="") as f:  # Θ_0 of + fluctuations: ≤ 0.2
        csv.DictWriter(f, fieldnames=B_COLS).writerow(
            {c: v for c, v in boundary("_turb", "theta_0", "", 0, 0.2).items()})
    r = run("--tables", t, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    row = rows_of(tmp_path / "out" / "factors.md", "+ fluctuations", "Θ_0")
    # [0 − 0.35, 0.2 − 0.25]: lower than the model's whatever its value, but no value of its own
    assert row[4:] == ["≤ 0.200, a bound", "[-0.350, -0.050], no value", "lowers it"]


def rows_of(md, arm, quantity):
    for line in md.read_text().splitlines():
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if len(cells) > 3 and cells[2] == arm and cells[3] == quantity:
            return cells
    raise AssertionError(f"no row {arm} {quantity} in {md}")


def test_tables_without_an_arm_are_refused(tmp_path):
    r = run("--tables", tables(tmp_path, arms=("",)), "--out", tmp_path / "out")
    assert r.returncode == 2 and "no arm besides the study's model" in r.stderr
    assert not (tmp_path / "out").exists()


def test_missing_tables_are_refused(tmp_path):
    r = run("--tables", tmp_path / "none", "--out", tmp_path / "out")
    assert r.returncode == 2 and "missing table" in r.stderr


def test_one_sided_bounds_read_as_open_intervals():
    import importlib.util
    spec = importlib.util.spec_from_file_location("factors", SCRIPT)
    factors = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(factors)
    nan = math.nan
    assert factors.cell(nan, nan, 0.3) == "≤ 0.300, a bound"      # Θ_c below every sampled Θ
    assert factors.cell(nan, 0.2, nan) == "≥ 0.200, a bound"      # ... above every sampled Θ
    assert factors.cell(nan, nan, nan) == "—"
    assert factors.verdict(0.0, nan) == "no effect resolved"      # [0, ∞) holds 0
    assert factors.verdict(0.01, nan) == "raises it"
    assert factors.verdict(nan, -0.01) == "lowers it"
    assert factors.verdict(nan, nan) == "no interval"


def test_censored_failures_and_an_exponent_holding_zero_give_no_value(tmp_path):
    t = tables(tmp_path)
    with open(t / "runs.csv", "a", newline="") as f:  # a friction ramp that never failed
        csv.DictWriter(f, fieldnames=R_COLS).writerow(
            {"id": "f9", "role": "onset", "status": "t_max", "gamma": 0.25, "seed": 9,
             "theta_failure": "", "system": BASE + "_mu0.5"})
        csv.DictWriter(f, fieldnames=R_COLS).writerow(  # a hold neither at rest nor mobile
            {"id": "t0", "role": "onset", "status": "t_max", "gamma": 0.25, "seed": 0,
             "theta_failure": "", "system": BASE + "_turb"})
    with open(t / "boundaries.csv", "a", newline="") as f:  # the fit's Θ_c beside an exponent
        csv.DictWriter(f, fieldnames=B_COLS).writerow(  # whose interval holds 0
            {c: v for c, v in boundary("_turb", "theta_c_power_law", 0.45, 0.41, 0.8).items()})
    with open(t / "power_laws.csv", "a", newline="") as f:
        csv.DictWriter(f, fieldnames=P_COLS).writerow(
            {"system": BASE + "_turb", "quantity": "t_stop_excess", "critical_kind": "fitted",
             "exponent": 3.0, "exponent_lo": -1.0, "exponent_hi": 7.0})
    r = run("--tables", t, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    rows = read_rows(tmp_path / "out" / "factors.csv")
    f = rows[("friction", "theta_f_mean")]
    assert f["value"] == "" and f["note"] == "1 of 6 ramps never failed (censored)"
    assert f["verdict"] == "no value: 1 of 6 ramps never failed (censored)"
    for q in ("theta_c_fit", "ts_exponent"):
        assert rows[("fluctuations", q)]["value"] == ""
        assert rows[("fluctuations", q)]["verdict"] == "no value: no divergence resolved"
    assert rows[("fluctuations", "theta_0")]["verdict"] == (
        "no value: 1 of 1 ramps held neither at rest nor mobile to the horizon before any "
        "mobilisation")
    md = (tmp_path / "out" / "factors.md").read_text()
    assert "| 1 of 6 ramps never failed (censored) |" in md
