"""shields.Simulation: one bed and the engine that advances it (engine/simulation.hpp)."""

import json
import os
import tempfile

import numpy as np

from . import _core


class StateArray(np.ndarray):
    """A copy of Simulation.positions or Simulation.velocities that writes back.

    Item assignment (``a[...] = v``, ``a[k, 1] = y``, also through a slice of it) and in-place
    arithmetic (``a += d``) change the copy and then set the simulation's state with
    Simulation.set_state (validated: on refusal the copy is restored and Error raised). A copy
    taken before a step() refuses to write back (take the property again). Anything computed from
    it (``a * 2``) is a plain numpy array."""

    def __array_finalize__(self, obj):
        binding = getattr(obj, "_binding", None)
        # Views of a bound array stay bound; new arrays (results, copies) are not.
        if binding is not None and not (self.base is not None and np.may_share_memory(self, obj)):
            binding = None
        self._binding = binding

    def _write(self, do):
        b = self._binding
        if b is None:
            return do()
        owner, field, root, step = b
        if owner.step_count != step:
            raise _core.Error(f"this copy of Simulation.{field} was taken at step {step}; the "
                              f"simulation is at step {owner.step_count}: take it again")
        plain = root.view(np.ndarray)
        before = plain.copy()
        result = do()
        try:
            owner.set_state(**{field: plain})
        except BaseException:
            plain[...] = before
            raise
        plain[...] = getattr(owner._core, field)  # positions wrapped into [0, W)
        return result

    def __setitem__(self, key, value):
        self._write(lambda: np.ndarray.__setitem__(self, key, value))

    def __array_ufunc__(self, ufunc, method, *inputs, out=None, **kwargs):
        plain_inputs = [x.view(np.ndarray) if isinstance(x, StateArray) else x for x in inputs]
        if out is None:
            return getattr(ufunc, method)(*plain_inputs, **kwargs)
        bound = [o for o in out if isinstance(o, StateArray)]
        kwargs["out"] = tuple(o.view(np.ndarray) if isinstance(o, StateArray) else o for o in out)

        def do():
            return getattr(ufunc, method)(*plain_inputs, **kwargs)

        if bound:
            bound[0]._write(do)
        else:
            do()
        return out[0] if len(out) == 1 else out


def _bound(owner, field):
    values = getattr(owner._core, field)
    a = values.view(StateArray)
    a._binding = (owner, field, a, owner.step_count)
    return a


def _readonly(a):
    a.flags.writeable = False
    return a


class Simulation:
    """One bed, set up from a configuration exactly as `shields run` sets up its runs.

        Simulation(config=None, set=None, start_from=None, threads=None,
                   interrupt_checkpoint=None)

    config: a TOML file (None: defaults); set: {"section.key": value} as in shields.run;
    start_from: a run directory, state file (CSV, LAMMPS data) or checkpoint whose grains to start
    from (run.start_from); threads: run.threads. from_checkpoint(path) continues a checkpoint (of a
    Simulation or of a `shields run`) bit for bit.

    Arrays are copies, rows in grain-id order (``ids``), taken at each access: the engine's own
    order changes whenever its neighbour list re-sorts the grains, so no view into it is given.
    positions and velocities are StateArrays (writing into them sets the state); the others are
    read-only. step(n) releases the GIL; Ctrl-C stops it between two steps, writes
    interrupt_checkpoint (when set) and raises KeyboardInterrupt, leaving the bed at that step."""

    def __init__(self, config=None, set=None, start_from=None, threads=None,
                 interrupt_checkpoint=None, _core_sim=None):
        # A bed placed at random by the configuration (not a start state or a checkpoint): a
        # protocol that continues a bed at rest (B) is refused on it while it is at step 0.
        self._random_placement = start_from is None and _core_sim is None
        if _core_sim is None:
            _core_sim = _core.Simulation(None if config is None else os.fspath(config), set,
                                         None if start_from is None else os.fspath(start_from),
                                         threads)
        self._core = _core_sim
        self.interrupt_checkpoint = interrupt_checkpoint

    @classmethod
    def from_checkpoint(cls, path, interrupt_checkpoint=None):
        """The simulation of a checkpoint file (Simulation.checkpoint, or a run's checkpoint.bin)."""
        return cls(_core_sim=_core.Simulation.from_checkpoint(os.fspath(path)),
                   interrupt_checkpoint=interrupt_checkpoint)

    def __repr__(self):
        return (f"shields.Simulation(n={self.n}, width={self.width}, theta={self.theta}, "
                f"t={self.time}, step={self.step_count})")

    @property
    def interrupt_checkpoint(self):
        return self._core.interrupt_checkpoint or None

    @interrupt_checkpoint.setter
    def interrupt_checkpoint(self, path):
        self._core.interrupt_checkpoint = "" if path is None else os.fspath(path)

    def step(self, steps=1):
        """Advances `steps` time steps (docs/model.md §3, the step `shields run` takes)."""
        self._core.step(steps)

    def checkpoint(self, path):
        """Writes the bed and engine to `path` (the checkpoint format of docs/formats.md)."""
        self._core.checkpoint(os.fspath(path))

    def write_state(self, path, grain_stress=False):
        """Writes the grains as a state CSV (the final_state.csv format), usable as start_from;
        grain_stress=True adds the columns of output.grain_stress (moment_xx, moment_xy,
        moment_yx, moment_yy, pressure: docs/formats.md)."""
        self._core.write_state(os.fspath(path), bool(grain_stress))

    def set_state(self, positions=None, velocities=None, max_overlap=0.1):
        """Replaces positions and/or velocities ((n, 2) arrays, rows in grain-id order).

        Refused with Error (and nothing changed) when a value is not finite, a grain reaches
        through the wall (centre below (1 - max_overlap) D_i / 2) or two grains overlap by more
        than max_overlap of their contact distance. x is wrapped into [0, W); step and Θ are kept
        and forces and φ are recomputed at the new positions."""
        def arr(a):
            return None if a is None else np.ascontiguousarray(a, dtype=np.float64)

        self._core.set_state(arr(positions), arr(velocities), float(max_overlap))
        self._random_placement = False

    def run(self, protocol=None, out=None, set=None, operations=None, schedule=None,
            force=False, quiet=True, stop_at_step=None, max_wall=None, updaters=None,
            custom_force=None, log=None, log_interval=None):
        """Runs a registered protocol (fixed, A, B, schedule) on this bed with the run loop of
        `shields run`, and returns its result as a dict (docs/python.md, "Protocols on a
        Simulation").

        protocol: run.protocol (None: the configuration's); set: run.* and output.* settings
        ({"run.t_max": 50}; a setting of the bed is refused). out: the directory of the run's
        files (config.toml, timeseries.csv, ..., summary.json; None: a temporary directory,
        removed afterwards). operations, schedule, force, quiet, stop_at_step, max_wall,
        updaters, custom_force, log, log_interval: as in shields.run (the custom force acts
        during this run only). The bed is left where the run ended or stopped.

        Returns {"status", "completed", "exit_code", "results", "summary", "dir", "checkpoint"}:
        status and results are summary.json's (A: t_stop; B: theta_failure, ...), None when
        the run was stopped before its end (exit_code 3: an operation returned False,
        stop_at_step, max_wall)."""
        if isinstance(protocol, (int, float)) and not isinstance(protocol, bool):
            raise TypeError(f"Simulation.run({protocol!r}): run takes a protocol name (fixed, A, B, "
                            f"schedule), not a number of steps; sim.step({protocol!r}) advances the "
                            "bed by that many steps (HOOMD's run(N))")
        if protocol is not None and not isinstance(protocol, str):
            raise TypeError(f"Simulation.run: protocol must be a name (fixed, A, B, schedule), got "
                            f"{type(protocol).__name__}")
        chosen = protocol if protocol is not None else self._configured("protocol")
        if (chosen == "B" and self._random_placement and self.step_count == 0
                and not self._configured("start_from")):
            raise _core.Error("Simulation.run(protocol=\"B\"): protocol B continues a bed at rest, and "
                        "this one is the configuration's random placement at step 0 (the CLI "
                        "refuses it without run.start_from): give start_from, settle it first with "
                        "sim.run(protocol=\"A\"), or step it")
        loop = dict(operations=operations, schedule=schedule, updaters=updaters,
                    custom_force=custom_force, log=log, log_interval=log_interval)
        if out is None:
            with tempfile.TemporaryDirectory(prefix="shields-simulation-run-") as d:
                return self._run(protocol, d, set, False, quiet, stop_at_step, max_wall, loop,
                                 keep=False)
        return self._run(protocol, os.fspath(out), set, force, quiet, stop_at_step, max_wall,
                         loop, keep=True)

    def _configured(self, key):
        """The value of [run] `key` in the resolved configuration, as text (None: absent)."""
        section = None
        for line in self.config.splitlines():
            line = line.strip()
            if line.startswith("["):
                section = line.strip("[]")
            elif section == "run" and line.split("=", 1)[0].strip() == key:
                return line.split("=", 1)[1].strip().strip("'\"")
        return None

    def _run(self, protocol, out, set, force, quiet, stop_at_step, max_wall, loop, keep):
        code = self._core.run(protocol, set, out, bool(force), bool(quiet), stop_at_step,
                              max_wall, temporary_out=not keep, **loop)
        summary_path = os.path.join(out, "summary.json")
        summary = None
        if os.path.exists(summary_path):
            with open(summary_path) as f:
                summary = json.load(f)
        checkpoint = os.path.join(out, "checkpoint.bin")
        checkpoint = checkpoint if keep and os.path.exists(checkpoint) else None
        if code in (130, 143):  # SIGINT, SIGTERM: stopped with a checkpoint (kept with out)
            where = f"; checkpoint written to {checkpoint}" if checkpoint else ""
            raise KeyboardInterrupt(f"Simulation.run stopped at step {self.step_count}{where}")
        return {"status": summary["status"] if summary else None,
                "completed": summary is not None, "exit_code": code,
                "results": summary["results"] if summary else None, "summary": summary,
                "dir": out if keep else None, "checkpoint": checkpoint}

    def view(self):
        """Zero-copy, read-only views of the engine's arrays in its internal order, valid until
        the next step or set_state (an EngineView: ids, species, x, y, vx, vy, omega, fx, fy;
        valid, step, check()). See docs/python.md, "Views"."""
        return self._core.view()

    @property
    def positions(self):
        """(n, 2) x, y of every grain (D_s), id order; a StateArray."""
        return _bound(self, "positions")

    @positions.setter
    def positions(self, value):
        self.set_state(positions=value)

    @property
    def velocities(self):
        """(n, 2) v_x, v_y (V_s = sqrt(g' D_s)), id order; a StateArray."""
        return _bound(self, "velocities")

    @velocities.setter
    def velocities(self, value):
        self.set_state(velocities=value)

    @property
    def forces(self):
        """(n, 2) contact + wall + gravity force on every grain (m_s g'), id order (no drag)."""
        return _readonly(self._core.forces)

    @property
    def ids(self):
        """(n,) grain ids, ascending: row k of every array is grain ids[k]."""
        return _readonly(self._core.ids)

    @property
    def species(self):
        """(n,) 0 small, 1 large."""
        return _readonly(self._core.species)

    @property
    def diameters(self):
        """(n,) D_i (D_s)."""
        return _readonly(self._core.diameters)

    @property
    def phi(self):
        """(n,) local packing fraction φ_i (docs/model.md §4) at the current positions."""
        return _readonly(self._core.phi)

    @property
    def fluid_velocity(self):
        """(n,) fluid velocity u_i = v0 f(φ_i) at each grain (V_s)."""
        return _readonly(self._core.fluid_velocity)

    @property
    def fluctuation(self):
        """(n, 2) turbulent velocity fluctuation u'_i = σ_i ξ_i each grain's drag sees now, added
        to (u_i, 0) (docs/model.md "Turbulent fluctuations"); zeros when
        turbulence.fluctuations is off."""
        return _readonly(self._core.fluctuation)

    @property
    def grain_moments(self):
        """(n, 2, 2) each grain's force-moment tensor M^i = (1/r_i) Σ_j F^ij ⊗ r^ij (m_s g'),
        M[k, a, b] with a, b in (x, y), id order (docs/model.md §5; the pressure profile is its
        layer mean)."""
        return _readonly(self._core.grain_moments)

    @property
    def grain_pressure(self):
        """(n,) each grain's pressure p_i = -tr(M^i)/2 (m_s g'), compression positive, id order."""
        return _readonly(self._core.grain_pressure)

    @property
    def theta(self):
        """The Shields number Θ; setting it between steps changes v0 (as protocol B does)."""
        return self._core.theta

    @theta.setter
    def theta(self, value):
        self._core.theta = float(value)

    time = property(lambda self: self._core.time, doc="simulated time (tau_s)")
    step_count = property(lambda self: self._core.step_count, doc="steps taken since t = 0")
    dt = property(lambda self: self._core.dt, doc="time step (tau_s)")
    n = property(lambda self: self._core.n, doc="number of grains")
    width = property(lambda self: self._core.width, doc="horizontal period W (D_s)")
    threads = property(lambda self: self._core.threads, doc="OpenMP threads step() uses")
    config = property(lambda self: self._core.config,
                      doc="the resolved configuration (TOML), as a run's config.toml")
    neighbor_list_builds = property(lambda self: self._core.neighbor_list_builds)

    @property
    def observables(self):
        """The step observables of the last step (mean_vx, a_max, max_speed, kinetic_energy,
        contacts, and rotational_energy with friction; model/observables.hpp), and at_rest."""
        return self._core.observables

    @property
    def at_rest(self):
        """The test of rest at this step (a_max < a_thresh, every speed < v_thresh). A run's
        protocol uses the test over blocks instead where model.rest_window > 0
        (docs/protocols.md, "Rest under a forcing")."""
        return self._core.observables["at_rest"]

    def surface_height(self):
        """Height where the layer-averaged φ falls through 0.5 (D_s)."""
        return self._core.surface_height()

    def profile(self, bin=1.0):
        """The layer profile now (the columns of profiles.csv) as a DataFrame."""
        import io

        from . import _read_csv

        return _read_csv(io.StringIO(self._core.profile_csv(bin)))
