"""examples/factors/run.sh, the factor study in one command, on small plans made from the
study's own (two arms, one Γ, N = 25, 60 τ_s): both stages, the tables and the figure, and a
second invocation that resumes without running anything again."""
import os
import re
import sqlite3
import subprocess

from conftest import BINARY, example

SCRIPT = example("factors", "run.sh")


def small(text, cessation):
    text = re.sub(r"^n = 100$", "n = 25", text, flags=re.M)
    text = re.sub(r"^width = 12.5$", "width = 3.125", text, flags=re.M)
    text = text.replace('[[0.0, "off"], [0.5, "off"], [0.0, "random_walk"], [0.5, "random_walk"]]',
                        '[[0.0, "off"], [0.5, "off"]]')
    text = re.sub(r"^values = \[0.05, 0.075.*$", "values = [0.25]", text, flags=re.M)
    text = text.replace("t_max = 1000.0", "t_max = 60.0").replace("theta_max = 3.0", "theta_max = 1.5")
    if cessation:
        text = re.sub(r"^values = \[0.0, 0.1, 0.15.*$", "values = [0.0, 0.3, 0.6]", text, flags=re.M)
    else:
        text = text.replace("replicas = 13", "replicas = 3")
    return text


def plans(tmp_path):
    d = tmp_path / "plans"
    d.mkdir()
    for kind in ("cessation", "onset"):
        with open(example("factors", f"{kind}.toml")) as f:
            (d / f"{kind}.toml").write_text(small(f.read(), kind == "cessation"))
    return d


def run(*args):
    return subprocess.run(["bash", SCRIPT, *map(str, args)], capture_output=True, text=True,
                          env=dict(os.environ, SHIELDS=BINARY))


def done(catalog):
    with sqlite3.connect(catalog) as c:
        return c.execute("SELECT COUNT(*), MAX(finished_at) FROM runs WHERE state = 'done'").fetchone()


def test_both_stages_tables_figure_and_a_resume_that_runs_nothing(tmp_path):
    p, out = plans(tmp_path), tmp_path / "out"
    r = run(out, "--plans", p, "--jobs", "2", "--step", "0.05")
    assert r.returncode == 0, r.stderr
    assert "core-hours" in r.stdout                           # the costs, before each stage
    refine = (out / "refine.toml").read_text()
    assert 'name = "factors-cessation-refine"' in refine and "model.theta" in refine
    md = (out / "factors.md").read_text()
    assert "+ friction" in md and "Θ_c (bracket)" in md
    assert (out / "factors.png").stat().st_size > 0
    with open(out / "tables" / "runs.csv") as f:
        assert any("/refine," in line for line in f)          # the second stage is analysed
    before = {k: done(out / k / "catalog.sqlite") for k in ("cessation", "onset", "refine")}
    again = run(out, "--plans", p, "--jobs", "2", "--step", "0.05")
    assert again.returncode == 0, again.stderr
    assert {k: done(out / k / "catalog.sqlite") for k in before} == before
    assert (out / "refine.toml").read_text() == refine         # kept, not rewritten


def test_dry_run_prints_the_cost_and_writes_nothing(tmp_path):
    p, out = plans(tmp_path), tmp_path / "out"
    r = run(out, "--plans", p, "--dry-run")
    assert r.returncode == 0, r.stderr
    assert "core-hours" in r.stdout and not out.exists()


def test_an_unknown_option_or_a_missing_plan_is_exit_2(tmp_path):
    r = run(tmp_path / "out", "--fast")
    assert r.returncode == 2 and "unknown option --fast" in r.stderr
    r = run(tmp_path / "out", "--plans", tmp_path)
    assert r.returncode == 2 and "no plan" in r.stderr
    assert not (tmp_path / "out").exists()
