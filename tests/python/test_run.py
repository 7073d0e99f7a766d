"""shields.run / shields.resume: the same runs as `shields run`, bit for bit."""
import json
import os

import numpy as np
import pandas as pd
import pytest

import shields
from conftest import assert_same_run, cli, cli_error, example


def test_version_and_params():
    assert shields.__version__ == cli("--version").stdout.strip().split()[-1]
    table = shields.params()
    assert list(table.columns) == ["name", "section", "key", "kind", "default", "unit", "range",
                                   "doc", "reference"]
    # Row for row the table of `shields params --markdown` (the same parameter table; a '|' in a
    # doc is escaped there).
    markdown = cli("params", "--markdown").stdout.splitlines()
    assert len(table) > 30
    for row in table.itertuples():
        doc = row.doc.replace("|", "\\|")
        line = (f"| `{row.key}` | {row.kind} | `{row.default}` | {row.unit} | {row.range} | "
                f"{doc} | {row.reference} |")
        assert line in markdown, line
    theta = table.set_index("name").loc["model.theta"]
    assert theta["section"] == "model" and theta["range"] == "[0.0, inf)"


def test_python_run_equals_cli_run(tmp_path):
    sets = {"model.theta": 0.5, "system.seed": 3, "run.t_max": 4.0}
    r = shields.run(example("fixed.toml"), out=tmp_path / "py", set=sets)
    cli("run", example("fixed.toml"), "--set", "model.theta=0.5", "--set", "system.seed=3",
        "--set", "run.t_max=4", "--out", tmp_path / "cli", "--quiet")
    assert_same_run(tmp_path / "py", tmp_path / "cli")
    assert r.exit_code == 0 and r.completed and r.checkpoint is None
    with open(tmp_path / "py" / "summary.json") as f:
        assert r.summary == json.load(f)
    assert r.summary["results"]["final"]["contacts"] > 0
    ts = pd.read_csv(tmp_path / "cli" / "timeseries.csv", float_precision="round_trip")
    pd.testing.assert_frame_equal(r.timeseries, ts)
    assert list(r.timeseries.columns)[:3] == ["t", "theta", "mean_vx"]
    assert (r.timeseries["theta"] == 0.5).all()
    assert r.profiles is not None and "phi" in r.profiles.columns
    assert len(r.final_state) == 200 and {"id", "x", "y"} <= set(r.final_state.columns)
    assert r.events is None  # protocol fixed writes no events.csv


def test_protocols_a_then_b_equal_cli(tmp_path, small_config):
    a = {"run.protocol": "A", "run.t_max": 4.0, "model.theta": 0.0}
    shields.run(small_config, out=tmp_path / "pyA", set=a, quiet=True)
    cli("run", small_config, "--set", "run.protocol=A", "--set", "run.t_max=4", "--set",
        "model.theta=0", "--out", tmp_path / "cliA", "-q")
    assert_same_run(tmp_path / "pyA", tmp_path / "cliA")
    b = [("run.protocol", "B"), ("run.start_from", str(tmp_path / "pyA")),
         ("run.theta_start", 0.2), ("run.t_max", 3.0), ("run.check_window", 0.5)]
    rb = shields.run(small_config, out=tmp_path / "pyB", set=b, quiet=True)
    cli("run", small_config, "--set", "run.protocol=B", "--set",
        f"run.start_from={tmp_path / 'pyA'}", "--set", "run.theta_start=0.2", "--set",
        "run.t_max=3", "--set", "run.check_window=0.5", "--out", tmp_path / "cliB", "-q")
    # config.toml differs only in run.start_from's directory, written as given.
    assert_same_run(tmp_path / "pyB", tmp_path / "cliB",
                    files=("timeseries.csv", "profiles.csv", "final_state.csv", "events.csv"))
    assert rb.summary["protocol"] == "B" and rb.events is not None


def test_stop_and_resume_equal_uninterrupted(tmp_path, small_config):
    r = shields.run(small_config, out=tmp_path / "py", stop_at_step=1024, quiet=True)
    assert r.exit_code == 3 and not r.completed and r.summary is None
    assert os.path.exists(r.checkpoint)
    r2 = shields.resume(tmp_path / "py", quiet=True)
    assert r2.exit_code == 0 and r2.completed
    cli("run", small_config, "--out", tmp_path / "cli", "-q")
    assert_same_run(tmp_path / "py", tmp_path / "cli")


def test_existing_directory_refused_as_by_the_cli(tmp_path, small_config):
    shields.run(small_config, out=tmp_path / "r", quiet=True, set={"run.t_max": 0.5})
    before = (tmp_path / "r" / "summary.json").read_bytes()
    with pytest.raises(shields.Error) as e:
        shields.run(small_config, out=tmp_path / "r", quiet=True)
    assert str(e.value) == cli_error("run", small_config, "--out", tmp_path / "r")
    assert (tmp_path / "r" / "summary.json").read_bytes() == before
    shields.run(small_config, out=tmp_path / "r", quiet=True, force=True, set={"run.t_max": 0.25})
    assert shields.Run(tmp_path / "r").summary["simulated_time"] == pytest.approx(0.25, abs=1e-3)


def test_trajectory_frames_read_back_as_numpy(tmp_path):
    """Run.trajectory: the frames of trajectory.h5 and of frames/*.csv as dicts of numpy arrays,
    checked against h5py and pandas reading the same files."""
    import glob

    import h5py
    import numpy as np
    sets = {"run.t_max": 1.0, "output.trajectory_interval": 0.25}
    h5 = shields.run(example("fixed.toml"), out=tmp_path / "h5",
                     set={**sets, "output.trajectory_format": "h5md"}, quiet=True)
    traj = h5.trajectory
    assert len(traj) >= 4
    assert repr(traj) == f"shields.Trajectory({h5.dir!r}, {len(traj)} frames)"
    with h5py.File(tmp_path / "h5" / "trajectory.h5", "r") as f:
        pos = f["particles/all/position/value"][...]
        steps = f["particles/all/position/step"][...]
        # The H5MD units module: units of the values and of the times.
        unit = lambda d: f[d].attrs["unit"].decode() if isinstance(f[d].attrs["unit"], bytes) \
            else str(f[d].attrs["unit"])
        assert "units" in f["h5md/modules"]
        assert unit("particles/all/position/value") == "D_s"
        assert unit("particles/all/velocity/value") == "V_s"
        assert unit("particles/all/position/time") == "tau_s"
        assert "unit" not in f["particles/all/phi/value"].attrs
    assert pos.shape[0] == len(traj)
    for k in (0, len(traj) - 1):
        frame = traj[k]
        np.testing.assert_array_equal(frame["x"], pos[k, :, 0])
        np.testing.assert_array_equal(frame["y"], pos[k, :, 1])
        assert frame["step"] == steps[k]
    assert traj[-1]["time"] == traj[len(traj) - 1]["time"] > traj[0]["time"]
    assert [fr["step"] for fr in traj] == sorted(fr["step"] for fr in traj)
    with pytest.raises(IndexError):
        traj[len(traj)]
    table = traj.table()
    assert len(table) == sum(len(fr["x"]) for fr in traj)
    last_rows = table[table["frame"] == len(traj) - 1]
    np.testing.assert_array_equal(last_rows["x"].to_numpy(), traj[-1]["x"])
    assert (last_rows["time"] == traj[-1]["time"]).all()
    by_file = shields.read_trajectory(tmp_path / "h5" / "trajectory.h5")
    np.testing.assert_array_equal(by_file[-1]["vx"], traj[-1]["vx"])

    csv = shields.run(example("fixed.toml"), out=tmp_path / "csv",
                      set={**sets, "output.trajectory_format": "csv"}, quiet=True)
    files = sorted(glob.glob(str(tmp_path / "csv" / "frames" / "*.csv")))
    assert len(csv.trajectory) == len(files) == len(traj)
    last = pd.read_csv(files[-1], comment="#", float_precision="round_trip")
    np.testing.assert_array_equal(csv.trajectory[-1]["x"], last["x"].to_numpy())
    np.testing.assert_array_equal(csv.trajectory[-1]["vx"], last["vx"].to_numpy())
    # The two formats hold the same frames.
    np.testing.assert_array_equal(csv.trajectory[-1]["y"], traj[-1]["y"])

    bare = shields.run(example("fixed.toml"), out=tmp_path / "bare", set={"run.t_max": 0.2},
                       quiet=True)
    with pytest.raises(shields.Error, match="has no trajectory"):
        bare.trajectory
    # VTK and LAMMPS-dump trajectories: tests/python/test_trajectory_formats.py.


def test_final_state_reads_back_exactly(tmp_path, small_config):
    """final_state.csv's 17 digits read back to the engine's doubles with a correctly rounded
    parser: Run.final_state (pandas with float_precision="round_trip") and Python's float()
    (docs/formats.md, "Reading it exactly")."""
    sim = shields.Simulation(small_config)
    sim.step(3000)
    sim.write_state(tmp_path / "bed.csv")
    exact = pd.read_csv(tmp_path / "bed.csv", comment="#", float_precision="round_trip")
    assert np.array_equal(exact[["x", "y"]].to_numpy(), sim.positions)
    assert np.array_equal(exact[["vx", "vy"]].to_numpy(), sim.velocities)
    rows = [l.split(",") for l in (tmp_path / "bed.csv").read_text().splitlines()[5:]]
    assert np.array_equal(np.array([[float(r[3]), float(r[4])] for r in rows]), sim.positions)
    r = shields.run(small_config, out=tmp_path / "r", quiet=True)
    again = shields.Simulation(small_config)
    again.step(r.summary["steps"])
    assert np.array_equal(r.final_state.sort_values("id")[["x", "y"]].to_numpy(), again.positions)
