"""Turbulent fluctuations from Python (docs/model.md "Turbulent fluctuations"): the fluctuation
view, its scale σ_i = I u_i, the same run as the CLI's, and set_state keeping the eddies."""
import numpy as np
import pandas as pd

import shields
from conftest import cli

TURB = {"turbulence.fluctuations": "random_walk", "turbulence.intensity": 0.25,
        "turbulence.eddy_lifetime": 0.5, "model.theta": 0.5}


def test_fluctuation_is_zero_when_off_and_scaled_by_intensity_when_on(small_config):
    off = shields.Simulation(small_config)
    off.step(10)
    assert off.fluctuation.shape == (off.n, 2) and not off.fluctuation.any()
    sim = shields.Simulation(small_config, set=TURB)
    sim.step(2000)
    f, u = sim.fluctuation, sim.fluid_velocity
    assert f.shape == (sim.n, 2) and np.isfinite(f).all()
    xi = f / (0.25 * u[:, None])  # the eddies' standard normals
    assert 0.5 < xi.std() < 1.5 and abs(xi.mean()) < 0.5


def test_stepping_in_python_is_the_cli_run(tmp_path, small_config):
    sim = shields.Simulation(small_config, set=TURB)
    n_steps = 3000
    sim.step(n_steps)
    sets = [a for k, v in TURB.items() for a in ("--set", f"{k}={v}")]
    cli("run", small_config, *sets, "--set", f"run.t_max={n_steps * sim.dt!r}", "--out",
        tmp_path / "c", "-q")
    ref = pd.read_csv(tmp_path / "c" / "final_state.csv", comment="#",
                      float_precision="round_trip").sort_values("id")
    assert np.array_equal(sim.velocities, ref[["vx", "vy"]].to_numpy())


def test_set_state_keeps_the_eddies(small_config):
    a = shields.Simulation(small_config, set=TURB)
    b = shields.Simulation(small_config, set=TURB)
    a.step(500)
    b.step(500)
    b.set_state(positions=b.positions.copy(), velocities=b.velocities.copy())
    assert np.array_equal(a.fluctuation, b.fluctuation)
