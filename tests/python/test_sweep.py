"""shields.sweep / catalog / analyze: the sweep the CLI runs, its catalog and tables as DataFrames."""
import io
import json
import os

import pandas as pd
import pytest

import shields
from conftest import cli

PLAN = """
[sweep]
name = "tiny"
replicas = 1
seed = 7

[system]
n = 40
width = 10.0
initial_fraction = 0.35

[model]
gamma = 1.0
stiffness = 2000.0

[run]
t_max = 3.0

[output]
timeseries_interval = 0.5

[[axis]]
param = "model.theta"
values = [0.05, 0.4]

[[chain]]
name = "A"
[chain.run]
protocol = "A"

[[chain]]
name = "B"
from = "A"
[chain.run]
protocol = "B"
ramp_fraction = 0.2
t_hold_max = 1.0
t_max = 2.0
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    plan = d / "tiny.toml"
    plan.write_text(PLAN)
    res = shields.sweep(plan, out=d / "ps", jobs=2, quiet=True)
    return plan, d / "ps", res


def test_sweep_runs_every_run(swept):
    plan, out, res = swept
    assert res.exit_code == 0 and res.dir == str(out)
    ids = [json.loads(line)["id"] for line in cli("plan", plan, "--json").stdout.splitlines()]
    cat = res.catalog
    assert sorted(cat["id"]) == sorted(ids) and len(ids) == 4
    assert (cat["state"] == "done").all()
    for i in ids:
        assert (out / "runs" / i / "summary.json").exists()
    again = shields.sweep(plan, out=out, jobs=1, quiet=True)  # resumes: nothing left to run
    assert again.exit_code == 0
    pd.testing.assert_frame_equal(again.catalog, cat)


@pytest.mark.parametrize("all_columns", [False, True])
def test_catalog_equals_cli_csv(swept, all_columns):
    _, out, _ = swept
    args = ["catalog", out, "--csv"] + (["--all-columns"] if all_columns else [])
    ref = pd.read_csv(io.StringIO(cli(*args).stdout), float_precision="round_trip")
    df = shields.catalog(out, all_columns=all_columns)
    pd.testing.assert_frame_equal(df, ref)
    assert len(df) == 4 and list(df.columns) == list(ref.columns)
    assert ("config" in df.columns) == all_columns and ("summary" in df.columns) == all_columns


def test_analyze_returns_the_cli_tables(swept, tmp_path):
    _, out, _ = swept
    tables = shields.analyze([out], out=tmp_path / "py", n_boot=0)
    cli("analyze", out, "--out", tmp_path / "cli", "--n-boot", "0", "-q")
    csvs = sorted(f for f in os.listdir(tmp_path / "cli") if f.endswith(".csv"))
    assert sorted(f"{k}.csv" for k in tables) == csvs and csvs
    for f in csvs:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
        pd.testing.assert_frame_equal(tables[f[:-4]], pd.read_csv(tmp_path / "cli" / f, float_precision="round_trip"))
    assert tables.runs == 4
    with pytest.raises(shields.Error):
        shields.analyze([tmp_path / "nowhere"], out=tmp_path / "x")


def test_analyze_reads_the_columns_it_needs_by_name_and_refuses_runs_without_them(swept,
                                                                                  tmp_path):
    _, full, _ = swept
    # The columns chosen, in another order: the flow curves read mean_vx by name.
    plan = tmp_path / "chosen.toml"
    plan.write_text(PLAN.replace("timeseries_interval = 0.5",
                                 'timeseries_interval = 0.5\ntimeseries_columns = '
                                 '"potential_energy mean_vx"'))
    shields.sweep(plan, out=tmp_path / "chosen", jobs=2, quiet=True)
    cli("analyze", full, "--out", tmp_path / "full", "--n-boot", "0", "-q")
    cli("analyze", tmp_path / "chosen", "--out", tmp_path / "T", "--n-boot", "0", "-q")
    flow = (tmp_path / "T" / "flow_curves.csv").read_text()
    assert flow == (tmp_path / "full" / "flow_curves.csv").read_text() and flow.count("\n") > 1
    # Without mean_vx: refused, naming the column and the run, before any table is written.
    plan.write_text(PLAN.replace("timeseries_interval = 0.5",
                                 'timeseries_interval = 0.5\ntimeseries_columns = "theta a_max"'))
    shields.sweep(plan, out=tmp_path / "few", jobs=2, quiet=True)
    p = cli("analyze", tmp_path / "few", "--out", tmp_path / "T2", "--n-boot", "0", check=False)
    assert p.returncode == 2, p.stderr
    assert "has no column 'mean_vx'" in p.stderr and "-r0-A (" in p.stderr
    assert "output.timeseries_columns" in p.stderr and not (tmp_path / "T2").exists()
    with pytest.raises(shields.Error, match="has no column 'mean_vx'"):
        shields.analyze([tmp_path / "few"], out=tmp_path / "T3", n_boot=0)
