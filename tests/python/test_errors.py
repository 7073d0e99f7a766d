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
    # The CLI's message, naming the argument the Python user gave (set=), not --set.
    assert msg.startswith("set: unknown parameter 'model.thta'")
    assert "--set" not in msg
    assert "--" + msg == cli_error("run", small_config, "--set", "model.thta=0.5", "--out",
                                   tmp_path / "c")
    assert not os.path.exists(tmp_path / "r")
    with pytest.raises(shields.Error, match="did you mean 'system.n'"):
        shields.Simulation(small_config, set={"sytem.n": 10})


def test_value_out_of_range_names_the_range(tmp_path, small_config):
    for sets, text in [({"model.theta": -1.0}, "model.theta=-1"),
                       ({"system.n": 1}, "system.n=1"),
                       ({"model.reference_diameter": "large"}, "model.reference_diameter=large")]:
        with pytest.raises(shields.Error) as e:
            shields.run(small_config, out=tmp_path / "r", set=sets)
        assert "--" + str(e.value) == cli_error("run", small_config, "--set", text, "--out",
                                                tmp_path / "c")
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
    with pytest.raises(shields.Error, match="steps = -1: give a number >= 0"):
        sim.step(-1)
    with pytest.raises(shields.Error, match="model.theta"):
        sim.theta = -0.5
    assert sim.theta == 0.3


def test_options_are_checked_by_the_library_as_the_cli_checks_them(tmp_path, small_config):
    # One validation layer (src/shields/model/options.hpp) for both: the same values refused.
    for kw, text in [({"max_wall": 0}, r"max_wall \(--max-wall\) = 0"),
                     ({"max_wall": float("nan")}, r"max_wall \(--max-wall\) = nan"),
                     ({"max_wall": -5}, r"max_wall \(--max-wall\) = -5"),
                     ({"stop_at_step": -1}, r"stop_at_step \(--stop-at-step\) = -1: give a step"),
                     ({"stop_at_step": 0}, r"stop_at_step \(--stop-at-step\) = 0: give a step"),
                     ({"stop_at_step": 10.9}, r"stop_at_step \(--stop-at-step\) = 10.9: not an int"),
                     ({"stop_at_step": 2**70}, r"out of range")]:
        with pytest.raises(shields.Error, match=text):
            shields.run(small_config, out=tmp_path / "r", quiet=True, **kw)
        assert not os.path.exists(tmp_path / "r")
    cli_text = cli_error("run", small_config, "--max-wall", "0", "--out", tmp_path / "c")
    assert cli_text.startswith("max_wall (--max-wall) = 0: give a positive"), cli_text
    stopped = shields.run(small_config, out=tmp_path / "s", quiet=True, stop_at_step=5)
    assert stopped.exit_code == 3
    with pytest.raises(shields.Error, match=r"max_wall \(--max-wall\) = 0"):
        shields.resume(tmp_path / "s", max_wall=0)
    sim = shields.Simulation(small_config)
    with pytest.raises(shields.Error, match="steps = 1.5: not an integer"):
        sim.step(1.5)
    with pytest.raises(shields.Error, match=r"bin \(output.profile_bin\) = nan"):
        sim.profile(bin=float("nan"))
    plan = tmp_path / "plan.toml"
    plan.write_text("[sweep]\nreplicas = 2\n[system]\nn = 40\nwidth = 10.0\n[run]\nt_max = 0.5\n")
    for jobs in (0, -1, 100000):
        with pytest.raises(shields.Error, match=r"jobs \(--jobs\) = "):
            shields.sweep(plan, out=tmp_path / "sw", jobs=jobs, quiet=True)
        assert not os.path.exists(tmp_path / "sw")


def test_python_values_convert_or_raise_shields_errors(tmp_path, small_config):
    with pytest.raises(shields.Error, match="system.n = 1180591620717411303424: out of range"):
        shields.Simulation(set={"system.n": 2**70})
    sim = shields.Simulation(small_config, set={"output.profile_times": np.array([0.5, 1.0])})
    assert any(line.startswith("profile_times") and "0.5" in line for line in sim.config.splitlines())
    with pytest.raises(shields.Error, match="is a directory where a file belongs"):
        sim.checkpoint(tmp_path)
    with pytest.raises(shields.Error, match="it is a directory"):
        shields.Simulation.from_checkpoint(tmp_path)
    import stat
    for device in ("/dev/full", "/dev/null"):
        with pytest.raises(shields.Error, match="is a character device"):
            sim.checkpoint(device)
        with pytest.raises(shields.Error, match="is a character device"):
            sim.write_state(device)
        assert stat.S_ISCHR(os.stat(device).st_mode)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(shields.Error, match="is a fifo"):
        sim.write_state(fifo)
    with pytest.raises(shields.Error, match="it is a fifo"):
        shields.Simulation(fifo)


def test_run_on_garbage_files_raises_shields_errors(tmp_path, small_config):
    r = shields.run(small_config, out=tmp_path / "r", quiet=True)
    (tmp_path / "r" / "timeseries.csv").write_bytes(b"\xff\xfe\x00garbage\x9c\n\x80\x81\n")
    with pytest.raises(shields.Error, match="timeseries.csv: not a CSV file shields wrote"):
        r.timeseries
    (tmp_path / "r" / "summary.json").write_text("{not json")
    with pytest.raises(shields.Error, match="summary.json: not a summary shields wrote"):
        r.summary


def test_a_full_disk_under_an_h5md_trajectory_is_an_error_and_the_interpreter_exits_cleanly(
        tmp_path, small_config):
    import subprocess
    import sys
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root): not tested")
    try:
        st = os.statvfs(disk)
        (disk / "filler").write_bytes(b"x" * (st.f_bavail * st.f_frsize - 60 * 1024))
        code = (f"import shields\n"
                f"try:\n"
                f"    shields.run({str(small_config)!r}, out={str(disk / 'r')!r}, quiet=True,\n"
                f"                set={{'output.trajectory_interval': 0.01}})\n"
                f"except shields.Error as e:\n"
                f"    print('refused:', e)\n")
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=dict(os.environ))
        assert p.returncode == 0, (p.returncode, p.stdout, p.stderr)  # no crash at exit
        assert "refused:" in p.stdout and "disk full" in p.stdout, p.stdout
    finally:
        subprocess.run(["umount", "-l", str(disk)])


def test_bound_functions_name_their_arguments():
    """pybind11 lists unnamed arguments as arg0, arg1, ...: every function of shields._core and
    every method of its classes names them."""
    from shields import _core

    unnamed = []
    for name in dir(_core):
        obj = getattr(_core, name)
        members = [(name, obj)]
        if isinstance(obj, type):
            members += [(f"{name}.{m}", getattr(obj, m)) for m in vars(obj) if not m.startswith("__")]
        for label, f in members:
            if callable(f) and "arg0" in (getattr(f, "__doc__", None) or ""):
                unnamed.append(label)
    assert unnamed == []


def test_the_error_classes_are_named_as_imported():
    import traceback

    assert shields.Error.__module__ == "shields" and shields.NumericalError.__module__ == "shields"
    with pytest.raises(shields.Error) as e:
        shields.Simulation(set={"model.theta": -1})
    line = traceback.format_exception_only(e.type, e.value)[-1]
    assert line.startswith("shields.Error: set: model.theta: value -1")


def test_a_python_value_the_parameter_cannot_take_names_set():
    with pytest.raises(shields.Error, match=r"^set: model.theta: cannot use a Python dict"):
        shields.Simulation(set={"model.theta": {}})
