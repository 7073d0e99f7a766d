"""shields.read_trajectory for the VTK series and LAMMPS dumps a run writes: the frames of the
same run written as H5MD and CSV, to the written precision (all four formats write doubles in
round-trip precision, so: equal), and malformed files refused with the file and line."""
import os
import re
import shutil

import numpy as np
import pytest

import shields
from conftest import example

SETS = {"run.t_max": 1.0, "output.trajectory_interval": 0.25, "output.trajectory_forces": True}
GRAIN_ARRAYS = ("id", "x", "y", "vx", "vy", "diameter", "phi")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("formats")
    out = {}
    for fmt in ("h5md", "csv", "vtk", "lammps"):
        out[fmt] = shields.run(example("fixed.toml"), out=base / fmt, quiet=True,
                               set={**SETS, "output.trajectory_format": fmt}).dir
    return out


@pytest.mark.parametrize("fmt", ["vtk", "lammps"])
def test_the_frames_are_those_of_h5md_and_csv(runs, fmt):
    h5, csv, other = (shields.read_trajectory(runs[k]) for k in ("h5md", "csv", fmt))
    assert len(other) == len(h5) == len(csv) >= 4
    for a, b, c in zip(other, h5, csv):
        assert a["step"] == b["step"] == c["step"] and a["width"] == b["width"]
        for name in GRAIN_ARRAYS:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
            np.testing.assert_array_equal(a[name], c[name], err_msg=name)
        assert a["time"] == b["time"]  # a dump's: step * dt of the run's config.toml
        if fmt == "vtk":
            assert a["theta"] == b["theta"]
            np.testing.assert_array_equal(a["fx"], b["fx"])
            np.testing.assert_array_equal(a["fy"], b["fy"])
        else:
            assert np.isnan(a["theta"]) and "fx" not in a  # a dump holds neither


def test_read_trajectory_takes_the_files_themselves(runs):
    last = shields.read_trajectory(runs["h5md"])[-1]
    for path in (os.path.join(runs["vtk"], "trajectory"),
                 os.path.join(runs["vtk"], "trajectory", "frame.pvd"),
                 os.path.join(runs["lammps"], "trajectory.dump")):
        np.testing.assert_array_equal(shields.read_trajectory(path)[-1]["x"], last["x"])


def copy_run(src, dst):
    shutil.copytree(src, dst)
    return str(dst)


def edit(path, old, new, count=1):
    with open(path) as f:
        text = f.read()
    assert old in text, old
    with open(path, "w") as f:
        f.write(text.replace(old, new, count))


def test_malformed_vtk_files_are_refused_naming_file_and_line(runs, tmp_path):
    d = copy_run(runs["vtk"], tmp_path / "bad_vtk")
    pvd = os.path.join(d, "trajectory", "frame.pvd")
    vtp = sorted(p for p in os.listdir(os.path.join(d, "trajectory")) if p.endswith(".vtp"))
    first = os.path.join(d, "trajectory", vtp[0])
    with open(first) as f:
        good = f.read()
    with open(first, "w") as f:  # the first phi value replaced
        f.write(re.sub(r'(Name="phi" format="ascii">\n\s+)\S+', r"\1abc", good, count=1))
    traj = shields.read_trajectory(d)
    with pytest.raises(shields.Error, match=r"frame_000000000\.vtp: line \d+: DataArray 'phi': "
                                            r"'abc' is not a finite number"):
        traj[0]
    with open(first, "w") as f:  # one value more
        f.write(good.replace('Name="phi" format="ascii">\n', 'Name="phi" format="ascii">\n 0.5', 1))
    with pytest.raises(shields.Error, match=r"DataArray 'phi' has 201 values of 1 component\(s\); "
                                            r"expected 200 of 1"):
        traj[0]
    edit(first, 'Name="radius"', 'Name="size"')
    with pytest.raises(shields.Error, match="no DataArray 'radius': not a .vtp frame shields wrote"):
        traj[0]
    edit(pvd, vtp[1], "missing.vtp")
    with pytest.raises(shields.Error, match="missing.vtp"):
        traj[1]
    edit(pvd, 'type="Collection"', 'type="PolyData"')
    with pytest.raises(shields.Error, match=r"frame\.pvd.*not a VTK Collection"):
        shields.read_trajectory(d)


def test_malformed_lammps_dumps_are_refused_naming_file_and_line(runs, tmp_path):
    d = copy_run(runs["lammps"], tmp_path / "bad_dump")
    dump = os.path.join(d, "trajectory.dump")
    n = len(shields.read_trajectory(d))
    with open(dump) as f:
        lines = f.read().splitlines(keepends=True)
    # A half-written last frame (a run stopped while writing it) is not counted.
    with open(dump, "w") as f:
        f.writelines(lines[:-3])
    assert len(shields.read_trajectory(d)) == n - 1
    with open(dump, "w") as f:
        f.writelines(lines)
    first_row = lines[9]
    edit(dump, first_row, " ".join(first_row.split()[:-1]) + "\n")
    with pytest.raises(shields.Error, match=r"trajectory\.dump: line 10: atom row: 9 fields, "
                                            r"expected 10"):
        shields.read_trajectory(d)[0]
    edit(dump, "ITEM: BOX BOUNDS pp ff pp", "ITEM: BOX BOUNDS pp pp pp")
    with pytest.raises(shields.Error, match=r"line 5: expected 'ITEM: BOX BOUNDS pp ff pp'"):
        shields.read_trajectory(d)[0]
    with open(dump, "w") as f:
        f.write("not a dump\n")
    with pytest.raises(shields.Error, match="line 1: expected 'ITEM: TIMESTEP'"):
        shields.read_trajectory(d)


def test_h5md_species_element(runs, tmp_path):
    """particles/all/species (H5MD 1.1): one integer per grain, time-independent, 0 small and 1
    large, read back into every frame; a file without it (older runs) reads as before."""
    import h5py
    path = os.path.join(runs["h5md"], "trajectory.h5")
    with h5py.File(path, "r") as f:
        species = f["particles/all/species"]
        assert isinstance(species, h5py.Dataset) and species.dtype.kind == "i"
        values = species[...]
        ids = f["particles/all/id/value"][0]
        diameters = f["particles/all/diameter/value"][0]
    assert values.shape == ids.shape
    np.testing.assert_array_equal(values, (diameters > 1).astype(values.dtype))
    assert set(values) == {0, 1}
    traj = shields.read_trajectory(path)
    for frame in (traj[0], traj[-1]):
        np.testing.assert_array_equal(frame["species"], values)
    old = copy_run(runs["h5md"], tmp_path / "old")
    with h5py.File(os.path.join(old, "trajectory.h5"), "a") as f:
        del f["particles/all/species"]
    frame = shields.read_trajectory(old)[-1]
    assert "species" not in frame
    np.testing.assert_array_equal(frame["x"], traj[-1]["x"])


# Issue 37, group 5: the H5MD reader checks what the writer guarantees, as the other readers do
# (trajectory/frame.cpp, check_read_frame): NaN positions, a box edge of -8, species 7 and a
# position/step shorter than the data (5 of 22 frames returned, silently) are refused naming the
# file, the frame and the field.
@pytest.mark.parametrize("change, message", [
    ("nan", r"trajectory\.h5: frame at step 0: grain 3 \(id 3\): x = nan is not finite"),
    ("edge", r"trajectory\.h5: frame width -8 is not a positive number"),
    ("species", r"trajectory\.h5: frame at step 0: grain 2 \(id 2\): species 7 is not 0"),
    ("step", r"trajectory\.h5: /particles/all/position/step holds 2 entries for the \d+ frames"),
])
def test_h5md_values_the_writer_never_writes_are_refused(runs, tmp_path, change, message):
    import h5py
    d = copy_run(runs["h5md"], tmp_path / change)
    with h5py.File(os.path.join(d, "trajectory.h5"), "a") as f:
        if change == "nan":
            f["particles/all/position/value"][0, 3, 0] = np.nan
        elif change == "edge":
            f["particles/all/box/edges"][0] = -8.0
        elif change == "species":
            f["particles/all/species"][2] = 7
        else:
            f["particles/all/position/step"].resize((2,))
    with pytest.raises(shields.Error, match=message):
        t = shields.read_trajectory(d)
        t[0]


# Issue 37, group 2: Run's files and read_trajectory on a fifo come back at once with an error
# (Run(d).final_state blocked in open(); a fifo dump hung for more than 100 s).
def test_fifos_in_a_run_directory_are_refused_at_once(runs, tmp_path):
    import time
    d = copy_run(runs["lammps"], tmp_path / "fifo")
    for name in ("final_state.csv", "summary.json", "config.toml", "trajectory.dump"):
        os.remove(os.path.join(d, name))
        os.mkfifo(os.path.join(d, name))
    r = shields.Run(d)
    t0 = time.monotonic()
    for read in (lambda: r.final_state, lambda: r.summary, lambda: r.config,
                 lambda: shields.read_trajectory(d)):
        with pytest.raises(shields.Error, match="it is a fifo, not a regular file"):
            read()
    assert time.monotonic() - t0 < 5
