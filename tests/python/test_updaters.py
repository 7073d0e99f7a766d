"""Operations that act (docs/python.md): updaters that change the state between steps, a custom
force per grain, and quantities of one's own logged with the run; how a run records them, resumes
with them and refuses what would break the engine's invariants."""
import json

import numpy as np
import pandas as pd
import pytest

import shields
from conftest import assert_same_run, cli, read_bytes

GAMMA = 2.0  # drag rate: B_i = Γ D_i, m_i = D_i², so λ_i = B_i/m_i = Γ / D_i (docs/model.md §2)


@pytest.fixture
def dilute(tmp_path):
    """Twelve grains far apart, high above the wall, at Θ = 0 (no fluid flow: u = 0): each moves
    under gravity and its own linear drag alone, no contacts."""
    rows = ["id,x,y,diameter,vx,vy"]
    for k in range(12):
        d = 1.4 if k % 3 == 0 else 1.0
        rows.append(f"{k},{2.0 + 5.0 * k},{60.0 + 3.0 * (k % 4)},{d},0.0,0.0")
    state = tmp_path / "dilute.csv"
    state.write_text("\n".join(rows) + "\n")
    config = tmp_path / "dilute.toml"
    config.write_text(f"""
[system]
n = 12
width = 60.0
size_ratio = 1.4

[model]
theta = 0.0
gamma = {GAMMA}

[run]
protocol = "fixed"
t_max = 4.0
start_from = "{state}"

[output]
timeseries_interval = 0.5
""")
    return str(config)


def final(run_dir):
    return pd.read_csv(run_dir / "final_state.csv", comment="#",
                       float_precision="round_trip").sort_values("id").reset_index(drop=True)


def test_an_updater_that_sets_velocities_changes_the_trajectory_as_the_closed_form_says(
        dilute, tmp_path):
    plain = shields.run(dilute, out=tmp_path / "plain", quiet=True)
    seen = {}
    k = 1000

    def kick(state):
        if state.step == k:
            v = state.velocities
            v[:, 0] = 1.0
            state.velocities = v
            seen.update(x=state.positions[:, 0], d=state.diameters, dt=None)
        return True

    kicked = shields.run(dilute, out=tmp_path / "kicked", quiet=True, updaters=[(500, kick)])
    assert kicked.exit_code == 0 and "x" in seen
    dt = kicked.summary["dt"]
    steps = kicked.summary["steps"] - k
    lam = GAMMA / seen["d"]
    # Each step: O(dt/2) v <- v e^{-λ dt/2}, no horizontal force, A(dt) x += dt v, O(dt/2) again
    # (docs/model.md §3): after m steps v = e^{-λ m dt} and x = x_k + dt e^{-λ dt/2} Σ_j e^{-λ j dt}.
    v_expect = np.exp(-lam * steps * dt)
    x_expect = seen["x"] + dt * np.exp(-lam * dt / 2) * (1 - np.exp(-lam * steps * dt)) / (
        1 - np.exp(-lam * dt))
    f = final(tmp_path / "kicked")
    np.testing.assert_allclose(f["vx"], v_expect, rtol=1e-10)
    width = kicked.summary["width"]
    np.testing.assert_allclose(np.mod(f["x"] - x_expect + width / 2, width) - width / 2, 0,
                               atol=1e-10)
    # Before the kick the two runs are the same; vertical motion is not changed by it.
    np.testing.assert_array_equal(f["vy"], final(tmp_path / "plain")["vy"])
    assert (final(tmp_path / "plain")["vx"] == 0).all()
    ts, ts0 = kicked.timeseries, plain.timeseries
    before = ts["t"] < k * dt - 1e-12
    pd.testing.assert_frame_equal(ts[before], ts0[before], check_dtype=False)
    # What changed the run is recorded.
    assert kicked.summary["operations"] == {"updaters": [500], "state_changes": 1,
                                            "custom_force": None}
    assert "changed by an updater every 500 steps" in kicked.config
    assert "operations" not in plain.summary and "logged" not in plain.summary
    assert "Python operations" not in plain.config


def test_a_constant_custom_force_shifts_the_mean_velocity_by_f_over_b(dilute, tmp_path):
    F = 0.3
    n = 12
    force = np.zeros((n, 2))
    force[:, 0] = F
    r = shields.run(dilute, out=tmp_path / "f", quiet=True, custom_force=force,
                    set={"run.t_max": 12.0})
    f = final(tmp_path / "f")
    b = GAMMA * f["diameter"]  # B_i = Γ D_i; u = 0 at Θ = 0
    # Linear drag, steady state: B_i (v - u) = F, so Δv = F / B_i (the step's own map gives it
    # within (λ dt)²/24 ~ 1e-5).
    np.testing.assert_allclose(f["vx"], F / b, rtol=1e-4)
    assert r.summary["results"]["final"]["mean_vx"] == pytest.approx((F / b).mean(), rel=1e-4)
    assert r.summary["operations"]["custom_force"] == {"kind": "array"}
    assert "a custom force (a constant array)" in r.config


def test_a_custom_force_callable_resumes_bit_for_bit_and_only_with_itself(dilute, tmp_path):
    def push(state):
        f = np.zeros((len(state.ids), 2))
        f[:, 0] = 0.2 * np.sin(state.time) * state.diameters
        return f

    whole = shields.run(dilute, out=tmp_path / "whole", quiet=True, custom_force=(7, push),
                        log={"top": lambda s: s.positions[:, 1].max()})
    parts = shields.run(dilute, out=tmp_path / "parts", quiet=True, custom_force=(7, push),
                        log={"top": lambda s: s.positions[:, 1].max()}, stop_at_step=1000)
    assert parts.exit_code == 3
    for give, what in [({}, "custom force none"), ({"custom_force": (7, push)}, "logged \\[\\]"),
                       ({"custom_force": (8, push), "log": {"top": len}}, "callable every 8")]:
        with pytest.raises(shields.Error, match=f"this resume gives .*{what}.*resumes only with the same"):
            shields.resume(tmp_path / "parts", quiet=True, **give)
    p = cli("run", "--resume", tmp_path / "parts", "-q", check=False)
    assert p.returncode == 2 and "resumes only with the same" in p.stderr
    with pytest.raises(shields.Error, match="a run with a custom force.*shields.resume"):
        shields.Simulation.from_checkpoint(tmp_path / "parts" / "checkpoint.bin")
    done = shields.resume(tmp_path / "parts", quiet=True, custom_force=(7, push),
                          log={"top": lambda s: s.positions[:, 1].max()})
    assert done.exit_code == 0
    assert_same_run(tmp_path / "whole", tmp_path / "parts")


def test_updaters_resume_with_the_same_intervals(small_config, tmp_path):
    def cool(state):
        state.velocities = 0.5 * state.velocities

    whole = shields.run(small_config, out=tmp_path / "whole", quiet=True, updaters=[(400, cool)])
    parts = shields.run(small_config, out=tmp_path / "parts", quiet=True, updaters=[(400, cool)],
                        stop_at_step=1000)
    assert parts.exit_code == 3
    with pytest.raises(shields.Error, match=r"updaters every \[400\] steps.*gives updaters every \[\]"):
        shields.resume(tmp_path / "parts", quiet=True)
    shields.resume(tmp_path / "parts", quiet=True, updaters=[(400, cool)])
    assert_same_run(tmp_path / "whole", tmp_path / "parts")
    assert whole.summary["operations"]["state_changes"] == whole.summary["steps"] // 400


@pytest.mark.parametrize("change, message", [
    (lambda s: setattr(s, "velocities", np.full((len(s.ids), 2), np.nan)), "not a finite number"),
    (lambda s: setattr(s, "positions", s.positions * [1, 0]), "wall"),
    (lambda s: setattr(s, "velocities", np.zeros((3, 2))), "3 values for 120 grains"),
    (lambda s: setattr(s, "omega", np.zeros(len(s.ids))), "frictionless run"),
    (lambda s: setattr(s, "velocities", np.full((len(s.ids), 2), 1e9)), "in one step"),
])
def test_a_change_that_would_break_the_engine_is_refused(small_config, tmp_path, change, message):
    def act(state):
        before = state.velocities
        with pytest.raises(shields.Error, match=message):
            change(state)
        np.testing.assert_array_equal(state.velocities, before)  # nothing changed
        return False

    r = shields.run(small_config, out=tmp_path / "r", quiet=True, updaters=[(100, act)])
    assert r.exit_code == 3


def test_theta_is_set_only_where_the_protocol_takes_a_schedule(small_config, tmp_path):
    def hot(state):
        state.theta = 0.5

    r = shields.run(small_config, out=tmp_path / "fixed", quiet=True, updaters=[(1000, hot)])
    assert r.summary["theta"] == 0.5
    with pytest.raises(shields.Error, match="protocol A sets Θ itself"):
        shields.run(small_config, out=tmp_path / "a", quiet=True, updaters=[(1000, hot)],
                    set={"run.protocol": "A"})


def test_an_observer_may_not_change_the_state(small_config, tmp_path):
    def sneaky(state):
        state.velocities = state.velocities

    with pytest.raises(shields.Error, match="give it as updaters"):
        shields.run(small_config, out=tmp_path / "r", quiet=True, operations=[(100, sneaky)])


def test_timeseries_columns_of_ones_own(small_config, tmp_path):
    plain = shields.run(small_config, out=tmp_path / "plain", quiet=True)
    own = shields.run(small_config, out=tmp_path / "own", quiet=True,
                      set={"output.timeseries_columns": "default, potential_energy, step"},
                      log={"top": lambda s: float(s.positions[:, 1].max())})
    ts, ts0 = own.timeseries, plain.timeseries
    assert list(ts.columns) == list(ts0.columns) + ["potential_energy", "step", "top"]
    pd.testing.assert_frame_equal(ts[ts0.columns], ts0)
    np.testing.assert_array_equal(ts["step"], np.round(ts["t"] / own.summary["dt"]))
    assert (ts["potential_energy"] > 0).all()
    assert ts["top"].iloc[-1] == final(tmp_path / "own")["y"].max()
    assert own.summary["logged"] == {"potential_energy": ts["potential_energy"].iloc[-1],
                                     "step": own.summary["steps"], "top": ts["top"].iloc[-1]}
    for f in ("profiles.csv", "final_state.csv"):
        assert read_bytes(tmp_path / "plain" / f) == read_bytes(tmp_path / "own" / f)
    few = shields.run(small_config, out=tmp_path / "few", quiet=True,
                      set={"output.timeseries_columns": "theta a_max"})
    assert list(few.timeseries.columns) == ["t", "theta", "a_max"]


def test_a_bad_column_name_is_refused_naming_it_and_the_choices(small_config, tmp_path):
    with pytest.raises(shields.Error, match=r"unknown column 'mean_vz' \(did you mean 'mean_vx'\?\); "
                                            r"the columns are: default, t, theta, mean_vx"):
        shields.run(small_config, out=tmp_path / "bad", quiet=True,
                    set={"output.timeseries_columns": "mean_vz"})
    assert not (tmp_path / "bad").exists()
    p = cli("run", small_config, "--set", "output.timeseries_columns=a_max,a_max", "--out",
            tmp_path / "bad2", check=False)
    assert p.returncode == 2 and "column 'a_max' is named twice" in p.stderr
    assert not (tmp_path / "bad2").exists()
    for log, message in [({"a_max": len}, "is a column of timeseries.csv already"),
                         ({"2x": len}, "not a column name")]:
        with pytest.raises(shields.Error, match=message):
            shields.run(small_config, out=tmp_path / "bad3", quiet=True, log=log)
        assert not (tmp_path / "bad3").exists()


def test_simulation_run_takes_updaters_custom_forces_and_logs_as_shields_run(dilute, tmp_path):
    def kick(state):
        if state.step == 1000:
            v = state.velocities
            v[:, 0] = 1.0
            state.velocities = v

    force = np.zeros((12, 2))
    force[:, 0] = 0.05
    acts = dict(updaters=[(500, kick)], custom_force=force,
                log={"top": lambda s: float(s.positions[:, 1].max())})
    ref = shields.run(dilute, out=tmp_path / "ref", quiet=True, **acts)
    sim = shields.Simulation(dilute)
    r = sim.run(out=tmp_path / "sim", **acts)
    assert r["exit_code"] == 0
    # The same run through the same run loop: every file, the summary's record of what acted
    # and what was logged, and the logged column in timeseries.csv.
    assert_same_run(ref.dir, r["dir"])
    assert r["summary"]["operations"] == {"updaters": [500], "state_changes": 1,
                                          "custom_force": {"kind": "array"}}
    ts = ref.timeseries
    assert ts.columns[-1] == "top" and r["summary"]["logged"] == {"top": ts["top"].iloc[-1]}
    np.testing.assert_array_equal(sim.velocities, final(tmp_path / "sim")[["vx", "vy"]])
    # The custom force acted during that run only: afterwards the (contact-free) grains feel
    # gravity alone, and the next run is the bed's own.
    assert (sim.forces[:, 0] == 0).all() and (sim.forces[:, 1] < 0).all()
    assert "operations" not in sim.run(set={"run.t_max": 5.0})["summary"]


def test_simulation_run_stopped_with_updaters_resumes_with_them(dilute, tmp_path):
    def cool(state):
        state.velocities = 0.5 * state.velocities

    whole = shields.run(dilute, out=tmp_path / "whole", quiet=True, updaters=[(400, cool)])
    r = shields.Simulation(dilute).run(out=tmp_path / "parts", updaters=[(400, cool)],
                                       stop_at_step=1000)
    assert r["exit_code"] == 3 and r["checkpoint"]
    shields.resume(tmp_path / "parts", quiet=True, updaters=[(400, cool)])
    assert_same_run(whole.dir, tmp_path / "parts")


def test_a_view_of_the_engine_an_updater_replaced_keeps_its_memory(dilute, tmp_path):
    sim = shields.Simulation(dilute)
    seen = {}

    def move(state):
        if not seen:
            v = sim.view()
            seen.update(view=v, x=v.x, y=v.y, x0=v.x.copy(), y0=v.y.copy())
            p = state.positions
            p[:, 1] += 0.5
            state.positions = p  # the bed goes on in a new engine

    sim.run(updaters=[(500, move)], set={"run.t_max": 2.0})
    assert not seen["view"].valid
    with pytest.raises(shields.Error, match="take a new view"):
        seen["view"].x
    # The arrays of the view show the replaced engine's buffers, kept while the view lives
    # (freed, their first bytes would hold the allocator's own).
    np.testing.assert_array_equal(seen["x"], seen["x0"])
    np.testing.assert_array_equal(seen["y"], seen["y0"])


def log_lines(err):
    """The batch log's header names and its rows (lists of numbers) from a run's stderr."""
    lines = err.splitlines()
    header = next(line for line in lines if line.startswith("#"))
    rows = [[float(x) for x in line.split()] for line in lines if line.startswith("  ")]
    return header[1:].split(), rows


def test_logged_and_chosen_columns_are_on_the_batch_log_line_and_in_the_summary(
        small_config, tmp_path, capfd):
    r = shields.run(small_config, out=tmp_path / "own", log_interval=0.001,
                    set={"output.timeseries_columns": "default, potential_energy, step"},
                    log={"top": lambda s: float(s.positions[:, 1].max())})
    names, rows = log_lines(capfd.readouterr().err)
    # The line's own columns, then those the run logs beyond its defaults (step once).
    assert names == ["t", "theta", "mean_vx", "a_max", "step", "wall_s", "particle_steps/s",
                     "potential_energy", "top"]
    assert rows and all(len(row) == len(names) for row in rows)
    ts = r.timeseries
    for column in ("potential_energy", "top"):  # each the value at a row of timeseries.csv
        shown = [row[names.index(column)] for row in rows]
        assert all(np.isclose(ts[column], v, rtol=1e-5, atol=0).any() for v in shown), column
    last = ts.iloc[-1]
    assert r.summary["logged"] == {"potential_energy": last["potential_energy"],
                                   "step": int(last["step"]), "top": last["top"]}
    # The default run: the line and summary.json as they always were.
    plain = shields.run(small_config, out=tmp_path / "plain", log_interval=0.001)
    names, rows = log_lines(capfd.readouterr().err)
    assert names == ["t", "theta", "mean_vx", "a_max", "step", "wall_s", "particle_steps/s"]
    assert rows and "logged" not in plain.summary
