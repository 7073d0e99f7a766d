"""Per-grain stress (output.grain_stress, docs/model.md §5): each grain's force-moment tensor M^i
and its pressure -tr(M^i)/2 in final_state.csv, the H5MD and VTK frames and the Python views,
averaging over a layer to the pressure profile the run writes; off by default, and then every
file as without it."""
import numpy as np
import pandas as pd
import pytest

import shields
from conftest import read_bytes

MOMENT = ["moment_xx", "moment_xy", "moment_yx", "moment_yy"]


def read_state(path):
    return pd.read_csv(path, comment="#", float_precision="round_trip").sort_values("id")


def last_profile(run):
    p = run.profiles
    return p[p["snapshot"] == p["snapshot"].max()].reset_index(drop=True)


def test_grain_moments_average_over_a_layer_to_the_pressure_profile(small_config, tmp_path):
    r = shields.run(small_config, out=tmp_path / "s", quiet=True,
                    set={"output.grain_stress": True, "output.profile_bin": 2.0})
    state = read_state(tmp_path / "s" / "final_state.csv")
    assert MOMENT + ["pressure"] == list(state.columns[-5:])
    np.testing.assert_array_equal(state["pressure"],
                                  -0.5 * (state["moment_xx"] + state["moment_yy"]))
    prof = last_profile(r)
    width, bin_ = r.summary["width"], 2.0
    layer = np.floor(np.maximum(state["y"], 0) / bin_).astype(int)
    radius = 0.5 * state["diameter"]
    for k, row in prof.iterrows():
        grains = state[layer == k]
        assert len(grains) == row["count"]
        if not len(grains):
            continue
        # The profile's pressure is the layer's number mean of p_i (same summation order: id).
        assert grains["pressure"].mean() == pytest.approx(row["pressure"], rel=1e-12, abs=1e-12)
        # Its Love-Weber stresses are Σ_i -r_i M^i / (W h).
        for c, col in (("moment_xx", "stress_xx"), ("moment_yy", "stress_yy")):
            expect = -(radius[layer == k] * grains[c]).sum() / (width * bin_)
            assert expect == pytest.approx(row[col], rel=1e-10, abs=1e-12)
    assert prof["pressure"].max() > 0  # a loaded bed: compression positive


def test_default_outputs_have_no_stress_and_are_the_same_otherwise(small_config, tmp_path):
    plain = shields.run(small_config, out=tmp_path / "plain", quiet=True,
                        set={"output.trajectory_interval": 1.0})
    stress = shields.run(small_config, out=tmp_path / "stress", quiet=True,
                         set={"output.trajectory_interval": 1.0, "output.grain_stress": True})
    header = read_bytes(tmp_path / "plain" / "final_state.csv").decode().splitlines()[4]
    assert header == "id,species,diameter,x,y,vx,vy"
    for f in ("timeseries.csv", "profiles.csv"):
        assert read_bytes(tmp_path / "plain" / f) == read_bytes(tmp_path / "stress" / f), f
    # final_state.csv with the stress columns dropped is the default file, byte for byte.
    lines = read_bytes(tmp_path / "stress" / "final_state.csv").decode().splitlines(keepends=True)
    cut = "".join(l if l.startswith("#") else ",".join(l.rstrip("\n").split(",")[:7]) + "\n"
                  for l in lines)
    assert cut.encode() == read_bytes(tmp_path / "plain" / "final_state.csv")
    assert "moment" not in plain.trajectory[-1]


@pytest.mark.parametrize("fmt", ["h5md", "vtk"])
def test_trajectory_frames_carry_the_moments(small_config, tmp_path, fmt):
    r = shields.run(small_config, out=tmp_path / fmt, quiet=True,
                    set={"output.grain_stress": True, "output.trajectory_interval": 1.0,
                         "output.trajectory_format": fmt})
    last = r.trajectory[-1]
    state = read_state(tmp_path / fmt / "final_state.csv")
    assert last["moment"].shape == (120, 2, 2)
    np.testing.assert_array_equal(last["moment"].reshape(-1, 4), state[MOMENT].to_numpy())
    np.testing.assert_array_equal(last["pressure"], state["pressure"].to_numpy())


def test_simulation_views_give_the_moments(small_config, tmp_path):
    sim = shields.Simulation(small_config)
    sim.step(500)
    m, p = sim.grain_moments, sim.grain_pressure
    assert m.shape == (120, 2, 2) and p.shape == (120,)
    np.testing.assert_array_equal(p, -0.5 * (m[:, 0, 0] + m[:, 1, 1]))
    sim.write_state(tmp_path / "bed.csv", grain_stress=True)
    state = read_state(tmp_path / "bed.csv")
    np.testing.assert_array_equal(state[MOMENT].to_numpy(), m.reshape(-1, 4))
    prof = sim.profile(1.0)
    layer = np.floor(np.maximum(sim.positions[:, 1], 0)).astype(int)
    for k, row in prof.iterrows():
        if row["count"]:
            assert p[layer == k].mean() == pytest.approx(row["pressure"], rel=1e-12, abs=1e-12)
    seen = []
    shields.run(small_config, out=tmp_path / "r", quiet=True,
                operations=[(1000, lambda s: seen.append(s.grain_pressure.shape))])
    assert seen and seen[0] == (120,)
