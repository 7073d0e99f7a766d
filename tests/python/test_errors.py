"""Bad input raises shields.Error with the CLI's message; nothing is written; nothing crashes."""
import os

import numpy as np
import pytest

import shields
from conftest import cli_error


def test_misspelt_key_names_it_and_suggests(tmp_path, small_config):
    with pytest.raises(shields.Error) as e:
        shields.run(small_config, out=tmp_path / "r", set={"model.thta": 0.5})
    msg = str(e.value)
    assert "'model.thta'" in msg and "did you mean 'model.theta'" in msg
    assert msg == cli_error("run", small_config, "--set", "model.thta=0.5", "--out", tmp_path / "c")
    assert not os.path.exists(tmp_path / "r")
    with pytest.raises(shields.Error, match="did you mean 'system.n'"):
        shields.Simulation(small_config, set={"sytem.n": 10})


def test_value_out_of_range_names_the_range(tmp_path, small_config):
    for sets, text in [({"model.theta": -1.0}, "model.theta=-1"),
                       ({"system.n": 1}, "system.n=1"),
                       ({"model.reference_diameter": "large"}, "model.reference_diameter=large")]:
        with pytest.raises(shields.Error) as e:
            shields.run(small_config, out=tmp_path / "r", set=sets)
        assert str(e.value) == cli_error("run", small_config, "--set", text, "--out", tmp_path / "c")
    with pytest.raises(shields.Error, match=r"model.theta: value -1.0 is out of range \[0.0, inf\)"):
        shields.Simulation(set={"model.theta": -1})
    assert not os.path.exists(tmp_path / "r")


def test_bad_config_file_and_types(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[model]\nthetaa = 0.2\n")
    with pytest.raises(shields.Error) as e:
        shields.Simulation(bad)
    assert str(e.value) == cli_error("run", bad, "--out", tmp_path / "c")
    assert "bad.toml:2" in str(e.value)
    with pytest.raises(shields.Error, match="cannot read configuration"):
        shields.run(tmp_path / "missing.toml", out=tmp_path / "r")
    with pytest.raises(shields.Error, match="expected an integer"):
        shields.Simulation(set={"system.n": 10.5})
    with pytest.raises(shields.Error, match="cannot use a Python dict"):
        shields.Simulation(set={"model.theta": {}})
    with pytest.raises(shields.Error):
        shields.Simulation.from_checkpoint(tmp_path / "bad.toml")  # not a checkpoint
    with pytest.raises(shields.Error):
        shields.catalog(tmp_path)  # no catalog.sqlite
    with pytest.raises(shields.Error):
        shields.run(out=tmp_path / "b", set={"run.protocol": "B"})  # B needs start_from


def test_set_state_refuses_overlaps_and_the_wall(small_config):
    sim = shields.Simulation(small_config)
    before = sim.positions.copy()
    p = sim.positions.copy()
    p[1] = p[0] + [0.3, 0.0]  # centres 0.3 apart: a deep overlap
    with pytest.raises(shields.Error, match=r"grain \d+ overlaps grain \d+"):
        sim.set_state(positions=p)
    p = sim.positions.copy()
    p[7, 1] = 0.2  # below its radius: through the wall
    with pytest.raises(shields.Error, match=f"grain {sim.ids[7]}: y = 0.2 is below"):
        sim.set_state(positions=p)
    p[7, 1] = np.nan
    with pytest.raises(shields.Error, match="not finite"):
        sim.set_state(positions=p)
    with pytest.raises(shields.Error, match=r"shape \(n, 2\)"):
        sim.set_state(positions=np.zeros((3, 2)))
    # The same refusals through item assignment; the copy is restored, the bed unchanged.
    view = sim.positions
    with pytest.raises(shields.Error, match="below"):
        view[7, 1] = -1.0
    assert np.array_equal(view, before) and np.array_equal(sim.positions, before)
    with pytest.raises(shields.Error, match="below"):
        view[:, 1] -= 100.0
    assert np.array_equal(sim.positions, before)
    with pytest.raises(ValueError):
        sim.phi[0] = 1.0  # read-only copy
    with pytest.raises(shields.Error, match="must be >= 0"):
        sim.step(-1)
    with pytest.raises(shields.Error, match="model.theta"):
        sim.theta = -0.5
    assert sim.theta == 0.3
