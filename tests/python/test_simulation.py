"""shields.Simulation: the engine a run steps, its arrays after each step, state changes."""
import numpy as np
import pandas as pd
import pytest

import shields
from conftest import cli


def final_state(run_dir):
    return pd.read_csv(run_dir / "final_state.csv", comment="#", float_precision="round_trip").sort_values("id")


def test_arrays_after_step_are_the_cli_run_state(tmp_path, small_config):
    sim = shields.Simulation(small_config)
    assert sim.step_count == 0 and sim.time == 0.0 and sim.n == 120
    n_steps = 12000
    sim.step(n_steps)
    assert sim.step_count == n_steps and sim.time == n_steps * sim.dt
    # The CLI running the same configuration for exactly n_steps steps ends in the same state.
    cli("run", small_config, "--set", f"run.t_max={n_steps * sim.dt!r}", "--out", tmp_path / "c",
        "-q")
    ref = final_state(tmp_path / "c")
    assert np.array_equal(sim.ids, ref["id"].to_numpy())
    assert np.array_equal(sim.positions, ref[["x", "y"]].to_numpy())
    assert np.array_equal(sim.velocities, ref[["vx", "vy"]].to_numpy())
    assert np.array_equal(sim.diameters, ref["diameter"].to_numpy())
    assert np.array_equal(sim.species, (sim.diameters > 1).astype(np.uint8))
    assert sim.positions.shape == (120, 2) and sim.phi.shape == (120,)
    assert sim.forces.shape == (120, 2)
    assert ((sim.phi > 0) & (sim.phi < 1)).all()
    assert sim.neighbor_list_builds > 1  # re-sorted at least once: rows still follow ids
    obs = sim.observables
    assert obs["contacts"] > 0 and obs["mean_vx"] == pytest.approx(
        sim.velocities[:, 0].mean(), rel=1e-12)
    prof = sim.profile()
    assert {"y", "phi", "fluid_velocity"} <= set(prof.columns) and prof["count"].sum() == 120


def test_theta_between_steps(small_config):
    sim = shields.Simulation(small_config, set={"model.theta": 0.3})
    sim.step(200)
    u_before = sim.fluid_velocity
    sim.theta = 0.6
    assert sim.theta == 0.6
    # v0 scales with Θ, f(φ) is unchanged: the fluid velocity doubles.
    np.testing.assert_allclose(sim.fluid_velocity, 2 * u_before, rtol=1e-14, atol=0)
    sim.step(10)


def test_set_state_moves_grains_and_keeps_time(small_config):
    sim = shields.Simulation(small_config)
    sim.step(100)
    t = sim.time
    p = sim.positions
    p[:, 1] += 0.5  # the whole bed up by half a diameter, through the StateArray
    assert np.array_equal(sim.positions, p) and sim.time == t
    v = np.zeros((sim.n, 2))
    sim.velocities = v
    assert not sim.velocities.any()
    w = sim.width
    x0 = sim.positions[0, 0]
    q = sim.positions
    q[0, 0] = x0 + w  # wrapped back into [0, W), in the copy too
    assert q[0, 0] == pytest.approx(x0, abs=1e-12) and sim.positions[0, 0] == q[0, 0]
    stale = sim.positions
    sim.step(1)
    with pytest.raises(shields.Error, match="take it again"):
        stale[0, 1] = 3.0


def test_checkpoint_round_trip_is_bitwise(tmp_path, small_config):
    a = shields.Simulation(small_config)
    a.step(700)
    a.checkpoint(tmp_path / "state.bin")
    a.step(900)
    b = shields.Simulation.from_checkpoint(tmp_path / "state.bin")
    assert b.step_count == 700
    b.step(900)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities)
    # A state file as start_from (as run.start_from): the grains as written.
    a.write_state(tmp_path / "bed.csv")
    c = shields.Simulation(small_config, start_from=tmp_path / "bed.csv")
    assert np.array_equal(c.positions, a.positions) and c.step_count == 0


def test_step_releases_the_gil_and_refuses_a_second_caller(small_config):
    import threading

    sim = shields.Simulation(small_config)
    started = threading.Event()
    errors = []

    def stepping():
        started.set()
        sim.step(30000)

    worker = threading.Thread(target=stepping)
    worker.start()
    started.wait()
    ticks = 0
    while worker.is_alive():  # this thread runs Python while the other steps
        ticks += 1
        if ticks == 2000:
            try:
                sim.step(1)
            except RuntimeError as e:
                errors.append(str(e))
    worker.join()
    assert ticks > 2000 and sim.step_count == 30000
    assert errors == ["this Simulation is busy in another thread"]
