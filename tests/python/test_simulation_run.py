"""Simulation.run: the registered protocols run on a Simulation by the run loop of `shields run`
(the same files and summary as the CLI's run of the same configuration), its operations, and the
refusal of bad protocols and settings before anything runs (docs/python.md)."""
import numpy as np
import pandas as pd
import pytest

import shields
from conftest import assert_same_run, schedule_function, summary_without_timing

A_SETTINGS = {"run.protocol": "A", "run.t_max": 300.0, "model.theta": 0.0}


def final_state(run_dir):
    return pd.read_csv(run_dir / "final_state.csv", comment="#",
                       float_precision="round_trip").sort_values("id")


def test_protocol_a_on_a_simulation_is_the_cli_run(small_config, tmp_path):
    cli_run = shields.run(small_config, out=tmp_path / "cli", quiet=True, set=A_SETTINGS)
    assert cli_run.summary["status"] == "stopped"
    sim = shields.Simulation(small_config, set=A_SETTINGS)
    r = sim.run(out=tmp_path / "sim")
    assert r["exit_code"] == 0 and r["completed"] and r["dir"] == str(tmp_path / "sim")
    assert_same_run(cli_run.dir, r["dir"])  # config, time series, profiles, final state, summary
    assert r["status"] == "stopped" and r["results"] == cli_run.summary["results"]
    assert r["results"]["t_stop"] == cli_run.summary["results"]["t_stop"]
    # The bed is left at the end of the run: the final state, bit for bit.
    ref = final_state(tmp_path / "cli")
    assert sim.step_count == cli_run.summary["steps"]
    assert np.array_equal(sim.positions, ref[["x", "y"]].to_numpy())
    assert np.array_equal(sim.velocities, ref[["vx", "vy"]].to_numpy())
    # Without out: the same result, no directory kept.
    again = shields.Simulation(small_config, set=A_SETTINGS).run()
    assert again["dir"] is None and again["checkpoint"] is None
    assert again["results"] == r["results"] and again["status"] == "stopped"
    assert {k: v for k, v in again["summary"].items() if k != "performance"} == \
        summary_without_timing(r["dir"])


def test_protocol_b_on_a_simulation_is_the_cli_run(small_config, tmp_path):
    settle = shields.run(small_config, out=tmp_path / "settle", quiet=True, set=A_SETTINGS)
    b = {"run.protocol": "B", "run.start_from": settle.dir, "run.check_window": 0.5,
         "run.t_max": 3.0, "run.theta_start": 0.02, "run.ramp_fraction": 0.3,
         "run.t_hold_max": 1.0}
    cli_run = shields.run(small_config, out=tmp_path / "cli", quiet=True, set=b)
    sim = shields.Simulation(small_config, set=b)
    r = sim.run(out=tmp_path / "sim")
    assert_same_run(cli_run.dir, r["dir"], files=("config.toml", "timeseries.csv", "profiles.csv",
                                                  "final_state.csv", "events.csv"))
    assert r["status"] == cli_run.summary["status"]
    assert r["results"]["theta_failure"] == cli_run.summary["results"]["theta_failure"]
    assert sim.theta == cli_run.timeseries["theta"].iloc[-1]  # the Θ the ramp left
    # A Simulation of a settled bed given protocol B at run time: the same run again.
    sim2 = shields.Simulation(small_config, set=b)
    r2 = sim2.run(protocol="B")
    assert r2["results"] == r["results"]


def test_the_protocol_and_run_settings_are_chosen_at_run_time(small_config, tmp_path):
    sim = shields.Simulation(small_config)
    r = sim.run(protocol="schedule", set={"run.theta_schedule": [0.5, 0.4], "run.t_max": 1.0})
    assert r["status"] == "completed" and sim.theta == 0.4
    assert sim.time == pytest.approx(1.0, abs=sim.dt)
    # A second run continues the bed (the protocol starts anew; the clock is the bed's).
    steps = sim.step_count
    sim.run(protocol="fixed", set={"run.t_max": 2.0})
    assert sim.step_count > steps and sim.time == pytest.approx(2.0, abs=sim.dt)


def test_an_operation_returning_false_stops_the_run(small_config, tmp_path):
    sim = shields.Simulation(small_config)
    seen = []

    def watch(state):
        seen.append(state.step)
        return state.step < 300

    r = sim.run(out=tmp_path / "stopped", operations=[(10, watch)])
    assert r["exit_code"] == 3 and not r["completed"] and r["status"] is None
    assert r["results"] is None and r["checkpoint"] == str(tmp_path / "stopped" / "checkpoint.bin")
    assert seen[-1] == 300 and sim.step_count == 300
    # The checkpoint continues the run bit for bit, as a stopped shields.run's does.
    shields.resume(tmp_path / "stopped", quiet=True)
    whole = shields.run(small_config, out=tmp_path / "whole", quiet=True)
    assert_same_run(whole.dir, tmp_path / "stopped")


def test_a_schedule_function_runs_on_a_simulation(small_config, tmp_path):
    table = [0.5, 0.4, 1.0, 0.5]
    by_table = shields.run(small_config, out=tmp_path / "table", quiet=True,
                           set={"run.protocol": "schedule", "run.theta_schedule": table})

    theta_of = schedule_function(table, 0.3)

    sim = shields.Simulation(small_config)
    r = sim.run(out=tmp_path / "fn", schedule=(1, theta_of))
    assert r["status"] == "completed"
    for f in ("final_state.csv", "timeseries.csv"):
        assert (tmp_path / "fn" / f).read_bytes() == (tmp_path / "table" / f).read_bytes(), f
    assert by_table.summary["steps"] == sim.step_count


@pytest.mark.parametrize("kwargs, message", [
    ({"protocol": "C"}, r"run\.protocol.*'C'"),
    ({"set": {"model.theta": 0.5}}, r"'model\.theta' is a setting of the bed.*sim\.theta"),
    ({"set": {"system.n": 50}}, r"'system\.n' is a setting of the bed"),
    ({"set": {"run.dt_fraction": 0.01}}, r"'run\.dt_fraction' is a setting of the bed"),
    ({"set": {"run.t_maxx": 2}}, r"unknown parameter 'run\.t_maxx'.*run\.t_max"),
    ({"set": {"run.t_max": -1}}, r"run\.t_max"),
    ({"operations": [(0, print)]}, "give a step interval >= 1"),
    ({"operations": [(10, 5)]}, r"\(every, callable\) pairs"),
    ({"protocol": "A", "schedule": (1, lambda s: None)}, "sets Θ itself"),
    ({"stop_at_step": 0}, "stop_at_step"),
    # Issue 37, group 7: a stop or an end before the bed's own step and time.
    ({"stop_at_step": 3}, "the bed is at step 5 already"),
    ({"set": {"run.t_max": 0.002}}, r"run\.t_max = 0\.002 is not after the bed.s time"),
])
def test_bad_protocols_and_options_are_refused_before_anything_runs(small_config, tmp_path,
                                                                   kwargs, message):
    sim = shields.Simulation(small_config)
    sim.step(5)
    before = sim.positions.copy()
    with pytest.raises(shields.Error, match=message):
        sim.run(out=tmp_path / "bad", **kwargs)
    assert not (tmp_path / "bad").exists()
    assert sim.step_count == 5 and np.array_equal(sim.positions, before)


def test_protocol_b_needs_a_bed_at_theta_above_zero(tmp_path):
    sim = shields.Simulation(None, set={"system.n": 60, "system.width": 8.0, "model.theta": 0.0})
    sim.step(1)  # no longer the bare random placement (refused apart, below)
    with pytest.raises(shields.Error, match="Θ = 0; set sim.theta > 0"):
        sim.run(protocol="B", out=tmp_path / "b")
    assert not (tmp_path / "b").exists()


def test_the_simulation_is_busy_during_its_run(small_config):
    sim = shields.Simulation(small_config)
    errors = []

    def step_inside(state):
        try:
            sim.step(1)
        except RuntimeError as e:
            errors.append(str(e))
        # Reading the bed is allowed: the state the operation sees.
        assert np.array_equal(sim.positions, state.positions)
        return False

    sim.run(operations=[(5, step_inside)])
    assert errors and "busy" in errors[0] and sim.step_count == 5
    # Issue 37, group 7: it says that it is the run's own operation, not another thread.
    assert "busy in its own run()" in errors[0] and "another thread" not in errors[0], errors


# Issue 37, group 3: a schedule function's Θ = 1e6 passed the drag bound that refuses
# model.theta = 1e6, blew up (rc 4) and left sim.theta at 1e6; each value is checked before it
# is applied.
def test_a_schedule_functions_theta_is_under_model_thetas_bound(small_config, tmp_path):
    sim = shields.Simulation(small_config)
    theta = sim.theta
    with pytest.raises(shields.Error, match=r"schedule.*Θ = 1000000.*carries a grain"):
        sim.run(out=tmp_path / "s", schedule=(10, lambda s: 1e6 if s.step >= 100 else None))
    assert sim.theta == theta
    with pytest.raises(shields.Error, match=r"Θ = 1000000.*carries a grain"):
        shields.run(small_config, out=tmp_path / "r", quiet=True, schedule=(10, lambda s: 1e6))


def test_run_with_a_number_says_it_is_step(small_config):
    # HOOMD's sim.run(1000) habit: a clear TypeError naming sim.step, not pybind11's arg0 ... arg8.
    sim = shields.Simulation(small_config)
    with pytest.raises(TypeError, match=r"sim\.step\(1000\) advances the bed"):
        sim.run(1000)
    with pytest.raises(TypeError, match="protocol must be a name"):
        sim.run(["A"])
    assert sim.step_count == 0


def test_protocol_b_on_the_bare_random_placement_is_refused_as_the_cli_refuses_it(tmp_path):
    sim = shields.Simulation(None, set={"system.n": 60, "system.width": 8.0, "model.theta": 0.3})
    with pytest.raises(shields.Error, match="random placement at step 0"):
        sim.run(protocol="B", out=tmp_path / "b")
    assert not (tmp_path / "b").exists()
    assert sim.step_count == 0


def test_a_stopped_run_without_out_does_not_offer_a_removed_directory(small_config, capfd):
    sim = shields.Simulation(small_config)
    r = sim.run(stop_at_step=200, quiet=False)
    assert r["exit_code"] == 3 and r["dir"] is None and r["checkpoint"] is None
    err = capfd.readouterr().err
    assert "stopped at t =" in err and "temporary and not kept" in err
    assert "--resume" not in err
