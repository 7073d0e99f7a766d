"""shields from Python: the engine, runs, sweeps and their results (docs/python.md).

A thin layer over the C++ library (the compiled extension ``shields._core``): every run, step,
sweep, catalog export and analysis is the library's own code, as the ``shields`` command runs it;
this package only turns arguments into the library's types and results into dicts, numpy arrays
and pandas DataFrames.

    import shields
    r = shields.run("examples/fixed.toml", out="runs/m", set={"model.theta": 0.5})
    r.summary["results"], r.timeseries.tail()
    sim = shields.Simulation("examples/fixed.toml", set={"system.n": 400})
    sim.step(1000); sim.positions, sim.phi
"""

import io as _io
import json as _json
import os as _os
import signal as _signal
import stat as _stat
import sys as _sys
import warnings as _warnings

from . import _build_info, _core
from ._simulation import Simulation, StateArray

__version__ = _core.version
EngineView = _core.EngineView
__all__ = ["Error", "NumericalError", "Simulation", "EngineView", "StateArray", "Run", "Trajectory", "SweepResult", "Tables",
           "params", "resolved_config", "run", "resume", "sweep", "catalog", "catalog_summary",
           "analyze", "executable", "read_trajectory"]

Error = _core.Error
"""Bad input (unknown key, value out of range, unreadable file, ...): the CLI's message, exit 2."""
NumericalError = _core.NumericalError
"""A numerical blow-up (the CLI's exit status 4). A subclass of Error."""

# Exit statuses of `shields run` (run/run.hpp) and `shields sweep` (sweep/sweep.hpp).
_RUN_OK, _RUN_STOPPED, _RUN_NUMERICAL, _RUN_SIGINT, _RUN_SIGTERM = 0, 3, 4, 130, 143
_SWEEP_COMPLETE, _SWEEP_INTERRUPTED, _SWEEP_SOME_FAILED = 0, 3, 4


def _pandas():
    import pandas  # imported on first use: `import shields` works without pandas

    return pandas


def _read_csv(source, **kw):
    # The files hold doubles in round-trip precision: read them back to the same bits.
    return _pandas().read_csv(source, float_precision="round_trip", **kw)


def _open_input(path, mode="r"):
    """`path` opened for reading as the library opens every input (base/durable_file.hpp,
    InputFile): regular files only, opened with O_NONBLOCK so that a fifo cannot block the open,
    checked with fstat on the descriptor, then blocking again. Raises Error naming the file."""
    try:
        fd = _os.open(path, _os.O_RDONLY | _os.O_NONBLOCK | getattr(_os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise
    except OSError as e:
        raise Error(f"cannot read '{path}': {e.strerror}") from None
    try:
        mode_bits = _os.fstat(fd).st_mode
        if not _stat.S_ISREG(mode_bits):
            kind = ("a directory" if _stat.S_ISDIR(mode_bits) else
                    "a fifo" if _stat.S_ISFIFO(mode_bits) else
                    "a character device" if _stat.S_ISCHR(mode_bits) else
                    "a block device" if _stat.S_ISBLK(mode_bits) else
                    "a socket" if _stat.S_ISSOCK(mode_bits) else "not a regular file")
            raise Error(f"cannot read '{path}': it is {kind}, not a regular file")
        _os.set_blocking(fd, True)
        f = open(fd, mode)
    except BaseException:
        _os.close(fd)
        raise
    return f


def _path(p):
    return None if p is None else _os.fspath(p)


def params():
    """The parameter table (`shields params`) as a DataFrame, one row per parameter, with columns
    name, section, key, kind, default, unit, range, doc, reference."""
    return _pandas().DataFrame(_core.params())


def resolved_config(config=None, set=None):
    """The resolved configuration (every parameter) as TOML text, as a run's config.toml."""
    return _core.resolved_config(_path(config), set)


def executable():
    """The `shields` binary that runs a sweep's runs: $SHIELDS_EXECUTABLE if set, else the binary
    of the build this package belongs to (installed: the one installed with it)."""
    return _os.environ.get("SHIELDS_EXECUTABLE") or _os.path.normpath(
        _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), _build_info.EXECUTABLE))


class Run:
    """A run directory (`docs/formats.md`) and how the call that ran it ended.

    exit_code is `shields run`'s status (0 done, 3 stopped with a checkpoint by stop_at_step or
    max_wall). summary is summary.json as a dict (None until the run has finished); timeseries,
    profiles, events and final_state read the CSV files into DataFrames on each access."""

    def __init__(self, directory, exit_code=0):
        self.dir = _os.fspath(directory)
        self.exit_code = exit_code

    def __repr__(self):
        return f"shields.Run({self.dir!r}, exit_code={self.exit_code})"

    def _file(self, name):
        return _os.path.join(self.dir, name)

    @property
    def completed(self):
        return _os.path.exists(self._file("summary.json"))

    @property
    def checkpoint(self):
        """DIR/checkpoint.bin when the run stopped before its end (continue with resume), else None."""
        p = self._file("checkpoint.bin")
        return p if _os.path.exists(p) else None

    @property
    def summary(self):
        if not self.completed:
            return None
        try:
            with _open_input(self._file("summary.json")) as f:
                return _json.load(f)
        except (UnicodeDecodeError, ValueError) as e:  # JSONDecodeError is a ValueError
            raise Error(f"{self._file('summary.json')}: not a summary shields wrote "
                        f"({type(e).__name__}: {e})") from None

    @property
    def config(self):
        with _open_input(self._file("config.toml")) as f:
            return f.read()

    def _csv(self, name, **kw):
        p = self._file(name)
        if not _os.path.lexists(p):
            return None
        try:
            with _open_input(p) as f:
                return _read_csv(f, **kw)
        except (UnicodeDecodeError, ValueError) as e:  # pandas' ParserError is a ValueError
            raise Error(f"{p}: not a CSV file shields wrote ({type(e).__name__}: {e})") from None

    @property
    def timeseries(self):
        return self._csv("timeseries.csv")

    @property
    def profiles(self):
        return self._csv("profiles.csv")

    @property
    def events(self):
        return self._csv("events.csv")

    @property
    def final_state(self):
        return self._csv("final_state.csv", comment="#")

    @property
    def trajectory(self):
        """The run's trajectory frames (trajectory.h5, frames/*.csv, the VTK series
        trajectory/frame.pvd or trajectory.dump) as a Trajectory: len(), indexing (negative too)
        and iteration give one dict per frame, numpy arrays of the grains (id, x, y, vx, vy,
        diameter, phi; fx, fy, omega and species where written) and step, time, theta, width.
        A LAMMPS dump holds neither time nor Θ: time is step * dt of the run's config.toml, theta
        NaN. A run without a trajectory raises shields.Error."""
        return Trajectory(self.dir)


def read_trajectory(path):
    """The frames of a trajectory as a Trajectory (see Run.trajectory): `path` is a run directory,
    or its trajectory.h5, frames/ directory, trajectory.dump, trajectory/ (VTK) directory or
    trajectory/frame.pvd."""
    path = _os.path.normpath(_os.fspath(path))
    name = _os.path.basename(path)
    if name == "frame.pvd":
        path = _os.path.dirname(path) or "."
        name = _os.path.basename(path)
    if name in ("trajectory.h5", "frames", "trajectory.dump") or (
            name == "trajectory" and _os.path.exists(_os.path.join(path, "frame.pvd"))):
        path = _os.path.dirname(path) or "."
    return Trajectory(path)


class Trajectory:
    """The frames of a run's trajectory, read on access (see Run.trajectory)."""

    def __init__(self, directory):
        self.dir = _os.fspath(directory)
        self._n = _core.trajectory_frame_count(self.dir)
        if self._n == 0:
            raise Error(f"'{self.dir}' has no trajectory frames to read: "
                        f"{_core.trajectory_no_frames_reason(self.dir)}")

    def __len__(self):
        return self._n

    def __getitem__(self, index):
        if not isinstance(index, int):
            raise TypeError(f"a frame index is an int, not {type(index).__name__}")
        k = index + self._n if index < 0 else index
        if not 0 <= k < self._n:
            raise IndexError(f"frame {index}: the trajectory has {self._n} frames")
        return _core.trajectory_frame(self.dir, k)

    def __iter__(self):
        return (self[k] for k in range(self._n))

    def __repr__(self):
        return f"shields.Trajectory({self.dir!r}, {self._n} frames)"

    def table(self):
        """Every frame as one long DataFrame: a row per grain and frame, columns frame, step,
        time, theta, then the frame's arrays (id, x, y, vx, vy, diameter, phi, ...)."""
        import pandas as pd
        parts = []
        for k, f in enumerate(self):
            n = len(f["x"])
            cols = {"frame": [k] * n, "step": [f["step"]] * n, "time": [f["time"]] * n,
                    "theta": [f["theta"]] * n}
            cols.update({name: v for name, v in f.items()
                         if name not in ("step", "time", "theta", "width")})
            parts.append(pd.DataFrame(cols))
        return pd.concat(parts, ignore_index=True)


def _finish_run(out, code):
    if code == _RUN_SIGINT:
        raise KeyboardInterrupt(f"run stopped; checkpoint written to {out}/checkpoint.bin "
                                f"(continue with shields.resume({out!r}))")
    if code == _RUN_SIGTERM:
        # Stopped with its checkpoint by SIGTERM: the signal goes on to this process's own
        # disposition (the default ends it, as it ends `shields run` with status 143).
        _signal.raise_signal(_signal.SIGTERM)
    return Run(out, code)


def run(config=None, out=None, set=None, force=False, quiet=False, stop_at_step=None,
        max_wall=None, operations=None, schedule=None, updaters=None, custom_force=None,
        log=None, log_interval=None):
    """`shields run CONFIG --out OUT --set k=v ...`: runs to the end and returns a Run.

    config: a TOML file (None: every parameter at its default). set: {"section.key": value} (or
    (name, value) pairs), applied in order; a str value is parsed as the command line parses it.
    force, quiet, stop_at_step, max_wall, log_interval: the CLI's --force, --quiet,
    --stop-at-step, --max-wall, --log-interval (where stderr is not a terminal: a log line every
    this many wall seconds, default 60).
    The GIL is released while it runs. Ctrl-C (SIGINT) writes OUT/checkpoint.bin, as the CLI does,
    and raises KeyboardInterrupt; resume(OUT) continues it bit for bit. Bad input raises Error
    (nothing written), a numerical blow-up NumericalError.

    operations: (every, callable) pairs, HOOMD's operations: each callable is called after every
    `every`-th step and after the last with a RunState (step, time, theta, positions, velocities,
    ids, diameters, phi, observables: copies, rows in grain-id order; valid during the call). It
    sees the bed without changing it: the run's files are those of the same run without it.
    Returning False stops the run with a checkpoint (exit_code 3; resume continues it); an
    exception does the same and is raised again.

    schedule: (every, callable), a Θ(t) schedule for run.protocol "fixed" or "schedule": the
    callable gets a RunState after every `every`-th step and returns None (Θ unchanged) or the Θ
    of the following steps. It is not kept in checkpoints: give it to resume again.

    updaters: (every, callable) pairs, HOOMD's updaters: as operations (not after the last step),
    with a RunState that may change the bed: state.positions = p, state.velocities = v,
    state.omega = w, state.theta = t or state.set(positions=..., velocities=..., omega=...,
    theta=...) (checked: finite, grains inside the box, one row per grain in id order; Θ only for
    run.protocol "fixed" or "schedule"). custom_force: an (n, 2) array (fx, fy per grain, id order,
    m_s g'), or (every, callable) returning one before the first step and after every every-th
    step, added to the force of every step. log: {name: callable}, quantities of one's own: each
    callable gets a RunState at every row of timeseries.csv, its number a column there (after the
    configured ones), its last value in summary.json's "logged" and on the batch log line (as the
    columns output.timeseries_columns names). A run
    with updaters or a custom force records them in config.toml and summary.json ("operations");
    a run with any of the three resumes only with the same given again (docs/python.md,
    "Operations that act")."""
    if out is None:
        raise Error("run: give out=DIR")
    out = _os.fspath(out)
    # stop_at_step and max_wall are converted and checked by the library, as the CLI's are.
    code = _core.run(_path(config), set, out, force, quiet, stop_at_step, max_wall, operations,
                     schedule, updaters, custom_force, log, log_interval)
    return _finish_run(out, code)


def resume(out, quiet=False, stop_at_step=None, max_wall=None, schedule=None, operations=None,
           updaters=None, custom_force=None, log=None, log_interval=None):
    """`shields run --resume OUT`: continues an interrupted run from OUT/checkpoint.bin (with the
    run's Θ schedule function, operations, updaters, custom force and logged quantities, if it
    had them: see run; the last three must be those the run started with)."""
    out = _os.fspath(out)
    code = _core.resume(out, quiet, stop_at_step, max_wall, schedule, operations, updaters,
                        custom_force, log, log_interval)
    return _finish_run(out, code)


class SweepResult:
    """A sweep directory and how the call ended: exit_code 0 (every run done or skipped by its
    `when`) or 4 (every run ended, some failed). catalog is `catalog(dir)`."""

    def __init__(self, directory, exit_code):
        self.dir = directory
        self.exit_code = exit_code

    def __repr__(self):
        return f"shields.SweepResult({self.dir!r}, exit_code={self.exit_code})"

    @property
    def catalog(self):
        return catalog(self.dir)


def sweep(plan, out, jobs=None, threads_per_run=None, retry_failed=False, quiet=False,
          progress_interval=None):
    """`shields sweep PLAN --out OUT [--jobs N ...]` on this machine (never MPI): every run of the
    plan, `jobs` at a time, each a `shields` process (executable()); calling it again resumes.

    Ctrl-C asks every run to checkpoint, waits for them and raises KeyboardInterrupt; the same call
    again continues the sweep."""
    out = _os.fspath(out)
    options = {"retry_failed": bool(retry_failed), "quiet": bool(quiet)}
    # Converted and checked by the library, as the CLI's options are.
    if jobs is not None:
        options["jobs"] = jobs
    if threads_per_run is not None:
        options["threads_per_run"] = threads_per_run
    if progress_interval is not None:
        options["progress_interval"] = progress_interval
    command = f"python: shields.sweep({_os.fspath(plan)!r}, out={out!r})"
    code = _core.sweep(_os.fspath(plan), out, executable(), options, command)
    if code == _SWEEP_INTERRUPTED:
        raise KeyboardInterrupt(f"sweep stopped, its runs checkpointed; call shields.sweep on "
                                f"{out!r} again to resume")
    if code == _SWEEP_SOME_FAILED:
        _warnings.warn(f"shields.sweep: some runs in {out} failed (see shields.catalog_summary)",
                       RuntimeWarning, stacklevel=2)
    return SweepResult(out, code)


def catalog(directory, all_columns=False):
    """The runs table of DIR/catalog.sqlite as a DataFrame: the rows and columns of
    `shields catalog DIR --csv` (with all_columns: --all-columns), parsed by pandas.read_csv (floats to the bit)."""
    text = _core.catalog_csv(_os.fspath(directory), bool(all_columns))
    return _read_csv(_io.StringIO(text))


def catalog_summary(directory):
    """`shields catalog DIR`: counts by state and status, and the failed runs with their errors."""
    return _core.catalog_summary(_os.fspath(directory))


class Tables(dict):
    """analyze()'s tables: {name: DataFrame}, name being the CSV file's stem; .dir is where the
    files are, .runs the number of done runs analysed, .lines the CLI's summary lines, .json the
    other results (analysis.json) when written."""


def analyze(dirs, out=None, n_boot=None, seed=None, confidence=None, flow_times=None,
            depth_bin=None, quiet=True):
    """`shields analyze DIR... --out OUT`: writes the tidy tables of docs/analysis.md into OUT
    (default FIRST_DIR/analysis) and returns them as DataFrames (Tables)."""
    if isinstance(dirs, (str, bytes, _os.PathLike)):
        dirs = [dirs]
    dirs = [_os.fspath(d) for d in dirs]
    if not dirs:
        raise Error("analyze: give at least one sweep directory")
    out = _os.path.join(dirs[0], "analysis") if out is None else _os.fspath(out)
    options = {k: v for k, v in dict(n_boot=n_boot, seed=seed, confidence=confidence,
                                     flow_times=flow_times, depth_bin=depth_bin).items()
               if v is not None}
    res = _core.analyze(dirs, out, options)
    tables = Tables()
    tables.dir, tables.runs, tables.lines, tables.json = out, res["runs"], res["lines"], None
    for f in res["files"]:
        f = _os.fspath(f)
        stem, ext = _os.path.splitext(_os.path.basename(f))
        if ext == ".csv":
            tables[stem] = _read_csv(f)
        elif ext == ".json":
            with open(f) as fh:
                tables.json = _json.load(fh)
    if not quiet:
        print(f"analysed {res['runs']} done runs from {len(dirs)} sweep(s); tables in {out}",
              file=_sys.stdout)
        for line in res["lines"]:
            print(f"  {line}", file=_sys.stdout)
    return tables
