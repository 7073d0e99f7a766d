"""examples/factors/refine.py on made-up first-stage tables: the added Θ, and a plan that
`shields plan` accepts with the first stage's seeds."""
import json
import os
import subprocess
import sys

from conftest import cli, example, write_csv

SCRIPT = example("factors", "refine.py")
BASE = example("factors", "cessation.toml")


def tables(folder):
    folder.mkdir()
    # The model at Γ 0.25: Θ_c interval (0.2, 0.25), 0.2 and 0.25 already run; friction at Γ 0.1:
    # (0.315, 0.345); fluctuations at Γ 1 with no value; friction at Γ 1 above every Θ (≥ 0.8);
    # the model at Γ 0.5 a tie at 0.6, so between its neighbours 0.55 and 0.65, not its interval.
    runs = [{"protocol": "A", "role": "cessation", "system": "G0.25_b4_n100_W12.5", "theta": t}
            for t in ("0.2", "0.25")]
    runs += [{"protocol": "A", "role": "cessation", "system": "G0.5_b4_n100_W12.5", "theta": t}
             for t in ("0.55", "0.6", "0.65")]
    runs.append({"protocol": "B", "role": "onset", "system": "G0.25_b4_n100_W12.5",
                 "theta": "0.22"})
    write_csv(folder / "runs.csv", ["protocol", "role", "system", "theta"], runs)
    write_csv(folder / "boundaries.csv", ["system", "gamma", "quantity", "value", "std_error",
                                          "method", "ci_lo", "ci_hi"], [
        {"system": "G0.25_b4_n100_W12.5", "gamma": "0.25", "quantity": "theta_c",
         "ci_lo": "0.2", "ci_hi": "0.25"},
        {"system": "G0.1_b4_n100_W12.5_mu0.5", "gamma": "0.1", "quantity": "theta_c",
         "ci_lo": "0.315", "ci_hi": "0.345"},
        {"system": "G1_b4_n100_W12.5_turb", "gamma": "1", "quantity": "theta_c",
         "ci_lo": "", "ci_hi": ""},
        {"system": "G1_b4_n100_W12.5_mu0.5", "gamma": "1", "quantity": "theta_c",
         "ci_lo": "0.8", "ci_hi": ""},
        {"system": "G0.5_b4_n100_W12.5", "gamma": "0.5", "quantity": "theta_c", "value": "0.6",
         "std_error": "0.05", "method": "tie", "ci_lo": "0.502", "ci_hi": "0.698"},
        {"system": "G0.25_b4_n100_W12.5", "gamma": "0.25", "quantity": "theta_0",
         "ci_lo": "0.1", "ci_hi": "0.5"}])


def refine(tmp_path, out):
    return subprocess.run([sys.executable, SCRIPT, str(tmp_path / "t"), "--base", BASE,
                           "--out", str(out)], capture_output=True, text=True)


def test_adds_the_untried_hundredths_inside_each_interval_on_the_first_stages_seeds(tmp_path):
    tables(tmp_path / "t")
    plan = tmp_path / "refine.toml"
    p = refine(tmp_path, plan)
    assert p.returncode == 0, p.stderr
    text = plan.read_text()
    assert "# no Θ_c in the first stage, not refined: G1_b4_n100_W12.5_turb" in text
    runs = [json.loads(line) for line in cli("plan", plan, "--json").stdout.splitlines()]
    points = sorted((r["params"]["model.friction"], r["params"]["model.gamma"],
                     r["params"]["model.theta"]) for r in runs if r["replica"] == 0)
    tie = [(g, t) for mu, g, t in points if g == 0.5]
    points = [p for p in points if p[1] != 0.5]
    assert points == [(0.0, 0.25, 0.21), (0.0, 0.25, 0.22), (0.0, 0.25, 0.23),
                      (0.0, 0.25, 0.24), (0.5, 0.1, 0.32), (0.5, 0.1, 0.33), (0.5, 0.1, 0.34),
                      (0.5, 1.0, 0.9), (0.5, 1.0, 1.0), (0.5, 1.0, 1.1), (0.5, 1.0, 1.2)]
    assert tie == [(0.5, 0.56), (0.5, 0.57), (0.5, 0.58), (0.5, 0.59), (0.5, 0.61),
                   (0.5, 0.62), (0.5, 0.63), (0.5, 0.64)]
    assert "# Θ_c above every sampled Θ, the grid extended upward: G1_b4_n100_W12.5_mu0.5" in text
    assert {r["params"]["turbulence.fluctuations"] for r in runs} == {"off"}
    first = [json.loads(line) for line in cli("plan", BASE, "--json").stdout.splitlines()]
    seeds = lambda rs: {r["replica"]: r["seed"] for r in rs}
    assert seeds(runs) == seeds(first)          # the same beds, replica by replica
    config = cli("plan", plan, "--config", runs[0]["id"]).stdout
    assert "t_max = 1000.0\n" in config and "protocol = 'A'" in config


def test_an_existing_plan_is_not_overwritten(tmp_path):
    tables(tmp_path / "t")
    plan = tmp_path / "refine.toml"
    plan.write_text("kept")
    p = refine(tmp_path, plan)
    assert p.returncode == 2 and "exists; not overwritten" in p.stderr
    assert plan.read_text() == "kept"


def test_a_missing_table_is_exit_2(tmp_path):
    p = refine(tmp_path, tmp_path / "refine.toml")
    assert p.returncode == 2 and "cannot read" in p.stderr
    assert not os.path.exists(tmp_path / "refine.toml")
