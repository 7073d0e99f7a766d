// shields._core.Simulation: one bed and its engine (engine/simulation.hpp), set up from a
// configuration by run/run_setup.hpp as `shields run` sets up its runs. Arrays cross into
// Python as copies in grain-id order (the engine's internal order changes when its neighbour list
// re-sorts the grains).
#include <algorithm>
#include <atomic>
#include <thread>
#include <chrono>
#include <memory>
#include <cmath>
#include <numeric>
#include <utility>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "shields/engine/state_check.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/io/state_file.hpp"
#include "shields/run/observers.hpp"
#include "shields/run/registry.hpp"
#include "shields/run/run.hpp"
#include "shields/run/run_checkpoint.hpp"
#include "shields/run/run_setup.hpp"

namespace shields::python {

namespace {

// The bed's arrays as numpy arrays (copies), rows in grain-id order: Simulation's getters and the
// RunState of a run's operations (run_operations.cpp) read them here.
std::vector<std::size_t> id_order(const Simulation& sim) {
  const auto& id = sim.state().id;
  std::vector<std::size_t> o(id.size());
  std::iota(o.begin(), o.end(), std::size_t{0});
  std::sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) { return id[a] < id[b]; });
  return o;
}

}  // namespace

Array pairs_of(const Simulation& sim, const std::vector<double>& a, const std::vector<double>& b) {
  const auto o = id_order(sim);
  Array out({static_cast<py::ssize_t>(o.size()), py::ssize_t{2}});
  auto r = out.mutable_unchecked<2>();
  for (std::size_t k = 0; k < o.size(); ++k) {
    r(k, 0) = a[o[k]];
    r(k, 1) = b[o[k]];
  }
  return out;
}

namespace {

template <class T, class F>
py::array_t<T> column_of(const Simulation& sim, F value) {
  const auto o = id_order(sim);
  py::array_t<T> out(static_cast<py::ssize_t>(o.size()));
  auto r = out.template mutable_unchecked<1>();
  for (std::size_t k = 0; k < o.size(); ++k) r(k) = value(o[k]);
  return out;
}

}  // namespace

Array positions_of(const Simulation& sim) { return pairs_of(sim, sim.state().x, sim.state().y); }
Array velocities_of(const Simulation& sim) { return pairs_of(sim, sim.state().vx, sim.state().vy); }
py::array_t<std::int64_t> ids_of(const Simulation& sim) {
  return column_of<std::int64_t>(sim, [&](std::size_t i) { return sim.state().id[i]; });
}
Array diameters_of(const Simulation& sim) {
  const Model& m = sim.model();
  return column_of<double>(sim, [&](std::size_t i) { return m.species[sim.state().species[i]].diameter; });
}
Array phi_of(Simulation& sim) {
  const std::vector<double>& p = sim.phi();
  return column_of<double>(sim, [&](std::size_t i) { return p[i]; });
}
Array moments_of(const Simulation& sim) {
  const auto o = id_order(sim);
  const std::vector<GrainMoment> m = sim.grain_moments();
  Array out({static_cast<py::ssize_t>(o.size()), py::ssize_t{2}, py::ssize_t{2}});
  auto r = out.mutable_unchecked<3>();
  for (std::size_t k = 0; k < o.size(); ++k)
    for (py::ssize_t c = 0; c < 4; ++c) r(k, c / 2, c % 2) = m[o[k]][static_cast<std::size_t>(c)];
  return out;
}
Array column_of_state(const Simulation& sim, const std::vector<double>& v) {
  return column_of<double>(sim, [&](std::size_t i) { return v[i]; });
}
Array grain_pressure_of(const Simulation& sim) {
  const std::vector<GrainMoment> m = sim.grain_moments();
  return column_of<double>(sim, [&](std::size_t i) { return -0.5 * (m[i][0] + m[i][3]); });
}
py::dict observables_of(const Simulation& sim) {
  const auto& o = sim.observables();
  py::dict d;
  for (const Observable& ob : step_observables) {  // model/observables.hpp
    if (ob.frictional_only && !sim.model().frictional()) continue;
    if (ob.count) d[ob.name] = ob.count(o);
    else d[ob.name] = ob.real(o);
  }
  d["at_rest"] = sim.at_rest();
  return d;
}

namespace {

// The settings a Simulation.run may change: those of the run (its protocol's and its outputs'),
// not those of the bed and its engine, which the Simulation holds already (docs/python.md).
void check_run_setting(const std::string& name) {
  static const char* const bed_settings[] = {"run.dt_fraction", "run.skin", "run.threads",
                                             "run.start_from", "run.theta_start"};
  const bool run_section = name.rfind("run.", 0) == 0 || name.rfind("output.", 0) == 0;
  if (run_section && std::find(std::begin(bed_settings), std::end(bed_settings), name) ==
                         std::end(bed_settings))
    return;
  throw Error("Simulation.run: set: '" + name + "' is a setting of the bed, which this "
              "Simulation holds already: give it to shields.Simulation(...)" +
              (name == "model.theta" ? std::string(" or set sim.theta") : std::string()) +
              "; run() takes the run.* and output.* settings of the protocol and its outputs");
}

// What keeps the memory of a Simulation's views alive (docs/python.md, "Views"): the arrays hold
// the Python Simulation (so the engine lives), and the engine that set_state replaced lives in
// the anchor its views hold.
struct ViewAnchor {
  std::unique_ptr<Simulation> retired;
};

class PySimulation {
 public:
  explicit PySimulation(RunSetup setup) : setup_(std::move(setup)) {}

  static std::unique_ptr<PySimulation> create(std::optional<std::string> config, py::object sets,
                             std::optional<std::string> start_from, std::optional<int> threads) {
    ParamSet params = make_params(config, sets);
    if (start_from) params.set("run.start_from", *start_from, "start_from");
    if (threads) params.set("run.threads", static_cast<std::int64_t>(*threads), "threads");
    py::gil_scoped_release release;
    return std::make_unique<PySimulation>(setup_run(std::move(params)));
  }
  static std::unique_ptr<PySimulation> from_checkpoint(const std::string& path) {
    py::gil_scoped_release release;
    CheckpointedRun c = read_run_checkpoint(path);
    // A run driven by a custom force is that force's run: a Simulation, which has none, would
    // continue another bed's motion (docs/python.md, "Custom forces").
    if (c.checkpoint.has_section("operations") &&
        c.checkpoint.section("operations").get<std::int64_t>("force_every") >= 0)
      throw Error("Simulation.from_checkpoint: '" + path +
                  "' is the checkpoint of a run with a custom force, which a Simulation does not "
                  "apply; continue it with shields.resume(DIR, custom_force=...)");
    return std::make_unique<PySimulation>(
        RunSetup{std::move(c.params), std::move(c.sim), nullptr});
  }

  // Advances `steps` steps with the GIL released, looking for signals (Ctrl-C) every ~20 ms
  // between two steps: a pending KeyboardInterrupt first writes `interrupt_checkpoint` (if set).
  void step(const py::object& steps_arg) {
    const std::int64_t steps = check_count(integer_arg(steps_arg, {"steps", ""}), {"steps", ""});
    Busy busy(*this);
    auto last_check = std::chrono::steady_clock::now();
    for (std::int64_t k = 0; k < steps;) {
      {
        py::gil_scoped_release release;
        for (; k < steps; ++k) {
          setup_.sim.step();
          check_numerics(setup_.sim);
          if ((k & 15) == 15) {
            const auto now = std::chrono::steady_clock::now();
            if (now - last_check > std::chrono::milliseconds(20)) {
              last_check = now;
              ++k;
              break;
            }
          }
        }
      }
      if (PyErr_CheckSignals() != 0) {
        if (!interrupt_checkpoint_.empty()) {
          py::error_scope pending;  // the KeyboardInterrupt, set again at the end of the scope
          write_checkpoint(interrupt_checkpoint_);
          PySys_WriteStderr("shields: stopped at t = %.6g (step %lld); checkpoint written to %s\n",
                            setup_.sim.time(), static_cast<long long>(setup_.sim.step_count()),
                            interrupt_checkpoint_.c_str());
        }
        throw py::error_already_set();
      }
    }
  }

  void write_checkpoint(const std::string& path) const {
    io::write_checkpoint(path, simulation_checkpoint(setup_.params, setup_.sim, 0.0));
  }
  void write_state(const std::string& path, bool grain_stress) const {
    const std::vector<GrainMoment> m =
        grain_stress ? setup_.sim.grain_moments() : std::vector<GrainMoment>{};
    io::write_state_csv(path, setup_.sim.state(), setup_.sim.model(), setup_.sim.time(),
                        setup_.sim.theta(), grain_stress ? &m : nullptr);
  }

  std::vector<std::size_t> order() const { return id_order(setup_.sim); }
  Array positions() const { return positions_of(setup_.sim); }
  Array velocities() const { return velocities_of(setup_.sim); }
  Array forces() const { return pairs_of(setup_.sim, setup_.sim.force_x(), setup_.sim.force_y()); }
  py::array_t<std::int64_t> ids() const { return ids_of(setup_.sim); }
  py::array_t<std::uint8_t> species() const {
    return column_of<std::uint8_t>(setup_.sim, [&](std::size_t i) { return state().species[i]; });
  }
  Array diameters() const { return diameters_of(setup_.sim); }
  Array phi() { return phi_of(setup_.sim); }
  Array fluid_velocity() {
    const std::vector<double>& u = setup_.sim.fluid_velocity();
    return column_of<double>(setup_.sim, [&](std::size_t i) { return u[i]; });
  }
  // u'_i of the turbulent fluctuations, (n, 2); zeros when they are off.
  Array fluctuation() const {
    const Simulation& sim = setup_.sim;
    if (!sim.eddies()) {
      const std::vector<double> zero(sim.state().size(), 0.0);
      return pairs_of(sim, zero, zero);
    }
    return pairs_of(sim, sim.fluctuation_x(), sim.fluctuation_y());
  }

  // New positions and/or velocities, rows in grain-id order (as the getters give them). Checked
  // (engine/state_check.hpp), then the engine restarts from them at the same step and Θ.
  void set_state(std::optional<Array> positions, std::optional<Array> velocities,
                 double max_overlap) {
    Busy busy(*this);
    if (!(max_overlap >= 0 && max_overlap < 1))
      throw Error("set_state: max_overlap must be in [0, 1)");
    State s = state();
    const auto o = order();
    auto take = [&](const std::optional<Array>& a, std::vector<double>& u, std::vector<double>& v,
                    const char* what) {
      if (!a) return;
      if (a->ndim() != 2 || a->shape(1) != 2 || static_cast<std::size_t>(a->shape(0)) != o.size())
        throw Error(fmt_shape(what, *a));
      auto r = a->unchecked<2>();
      for (std::size_t k = 0; k < o.size(); ++k) u[o[k]] = r(k, 0), v[o[k]] = r(k, 1);
    };
    take(positions, s.x, s.y, "positions");
    take(velocities, s.vx, s.vy, "velocities");
    for (auto& x : s.x) x -= s.width * std::floor(x / s.width);
    py::gil_scoped_release release;
    check_state(s, setup_.sim.model().size_ratio, {max_overlap, max_overlap});
    restart(std::move(s));
  }

  // Simulation.run (docs/python.md): the protocol of the configuration (or `protocol`), with the
  // run.* and output.* settings `sets`, on this bed, by the run loop of `shields run`.
  int run(const std::optional<std::string>& protocol, const py::object& sets,
          const std::string& out, bool force, bool quiet, const py::object& stop_at_step,
          const py::object& max_wall, const py::object& operations, const py::object& schedule,
          bool temporary_out, const py::object& updaters, const py::object& custom_force,
          const py::object& log, const py::object& log_interval) {
    Busy busy(*this);
    ParamSet params = setup_.params;
    if (protocol) params.set("run.protocol", *protocol, "protocol");
    apply_sets(params, sets, check_run_setting);
    const double theta = setup_.sim.theta();
    if (params.real("model.theta") != theta) params.set("model.theta", theta, "Simulation.theta");
    const std::string& name = params.string("run.protocol");
    if (find_protocol(name)->continues_a_bed && !(theta > 0))
      throw Error("Simulation.run: protocol " + name + " raises Θ from the bed's: this "
                  "Simulation is at Θ = 0; set sim.theta > 0 first");
    RunOptions opt = run_options(out, force, quiet, stop_at_step, max_wall, log_interval);
    opt.temporary_out = temporary_out;  // removed afterwards: no "continue with" it
    opt.replaced = [this](Simulation&& old) {  // by an updater: kept while its views live
      py::gil_scoped_acquire gil;
      retire(std::move(old));
    };
    // The custom force acts during this run only: afterwards the bed's forces are its own.
    struct DropForce {
      Simulation& sim;
      ~DropForce() {
        if (!sim.custom_force_x().empty()) sim.set_custom_force({}, {});
      }
    } drop{setup_.sim};
    return run_with_callbacks(opt, operations, schedule, [&](const RunOptions& o) {
      return run_simulation(std::move(params), o, setup_.sim);
    }, updaters, custom_force, log);
  }

  // Views (docs/python.md): valid while view_key() is the one they were taken at; the steps of
  // step() and run() may re-sort the engine's arrays, set_state replaces them.
  std::pair<std::int64_t, std::int64_t> view_key() const {
    return {restarts_, setup_.sim.step_count()};
  }
  const std::shared_ptr<ViewAnchor>& anchor() const { return anchor_; }

  double theta() const { return setup_.sim.theta(); }
  void set_theta(double theta) {
    Busy busy(*this);
    ParamSet check = setup_.params;  // validates Θ as the configuration would
    check.set("model.theta", theta, "theta");
    Model::from_params(check);
    setup_.sim.set_theta(theta);
  }

  py::dict observables() const { return observables_of(setup_.sim); }
  std::string profile_csv(const py::object& bin_arg) {
    const double bin = real_arg(bin_arg, {"bin", ""});  // checked by measure_profile
    Busy busy(*this);
    return profile_csv_rows(measure_profile(setup_.sim, bin), 0, true);
  }
  double surface() { return surface_height(setup_.sim); }

  const State& state() const { return setup_.sim.state(); }
  const Simulation& sim() const { return setup_.sim; }
  std::string config() const { return setup_.params.to_toml(); }
  std::string interrupt_checkpoint_;

 private:
  // One call at a time: another Python thread may not read or change the bed while it steps.
  struct Busy {
    explicit Busy(PySimulation& s) : s_(s) {
      if (s_.busy_.exchange(true)) {
        // The same thread: a call from inside the Simulation's own run (an operation or a
        // schedule function), which sees the bed but may not step or change it.
        if (s_.busy_thread_.load() == std::this_thread::get_id())
          throw std::runtime_error(
              "this Simulation is busy in its own run() (this call came from one of the run's "
              "operations or its schedule, on the same thread): an operation may read the bed "
              "but not step or change it; return False to stop the run, then step");
        throw std::runtime_error("this Simulation is busy in another thread");
      }
      s_.busy_thread_ = std::this_thread::get_id();
    }
    ~Busy() {
      s_.busy_thread_ = std::thread::id{};
      s_.busy_ = false;
    }
    PySimulation& s_;
  };
  static std::string fmt_shape(const char* what, const Array& a) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    return std::string("set_state: ") + what + " must have shape (n, 2), got " + shape + ")";
  }
  void restart(State s) {
    const Simulation& old = setup_.sim;
    Model model = old.model();  // the bed restarts at the Θ it is driven at now
    model.set_theta(old.theta());
    // Sorted and listed afresh at the new positions (the grains' old order is the cell order of
    // the positions of the last list build, which the list build needs).
    Simulation fresh(model, std::move(s), old.step_count());
    fresh.set_threads(old.requested_threads());
    fresh.take_eddies_of(old);  // the grains keep their eddies
    std::swap(setup_.sim, fresh);
    retire(std::move(fresh));
  }
  // The engine the bed left (set_state, an updater of run()): views taken before are no longer
  // valid, and while some live, its memory stays with them.
  void retire(Simulation old) {
    if (anchor_.use_count() > 1) {
      anchor_->retired = std::make_unique<Simulation>(std::move(old));
      anchor_ = std::make_shared<ViewAnchor>();
    }
    ++restarts_;
  }

  RunSetup setup_;
  std::atomic<bool> busy_{false};
  std::atomic<std::thread::id> busy_thread_{};
  std::int64_t restarts_ = 0;
  std::shared_ptr<ViewAnchor> anchor_ = std::make_shared<ViewAnchor>();
};

// Zero-copy, read-only views of the engine's arrays in its internal order (docs/python.md,
// "Views"): each array's base is this object, which holds the Python Simulation and the anchor of
// the engine's memory, so no array outlives the memory it shows. Its accessors refuse once the
// Simulation has stepped or its state was set (the arrays taken before then show whatever the
// engine's buffers hold: `valid` tells).
class EngineView {
 public:
  EngineView(py::object owner, const PySimulation& sim)
      : owner_(std::move(owner)), sim_(sim), anchor_(sim.anchor()), key_(sim.view_key()) {}
  bool valid() const { return sim_.view_key() == key_; }
  std::int64_t step() const { return key_.second; }
  void check() const {
    if (!valid())
      throw Error("this Simulation.view() was taken at step " + std::to_string(key_.second) +
                  (key_.first != sim_.view_key().first ? " before a set_state" : "") +
                  "; the simulation is at step " + std::to_string(sim_.view_key().second) +
                  ": its arrays may show other grains or fields now; take a new view");
  }
  const Simulation& sim() const {
    check();
    return sim_.sim();
  }

 private:
  py::object owner_;
  const PySimulation& sim_;
  std::shared_ptr<ViewAnchor> anchor_;
  std::pair<std::int64_t, std::int64_t> key_;
};

// A read-only array over `v`, owned by the view `self`.
template <class T>
py::array view_of(const py::object& self, const std::vector<T>& v) {
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(v.size())}, {}, v.data(), self);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

template <class F>
auto view_field(F field) {
  return [field](const py::object& self) {
    const EngineView& v = self.cast<const EngineView&>();
    return view_of(self, field(v.sim()));
  };
}

void bind_engine_view(py::module_& m) {
  py::class_<EngineView>(m, "EngineView")
      .def_property_readonly("valid", &EngineView::valid)
      .def_property_readonly("step", &EngineView::step)
      .def("check", &EngineView::check)
      .def_property_readonly("ids", view_field([](const Simulation& s) -> auto& { return s.state().id; }))
      .def_property_readonly("species", view_field([](const Simulation& s) -> auto& { return s.state().species; }))
      .def_property_readonly("x", view_field([](const Simulation& s) -> auto& { return s.state().x; }))
      .def_property_readonly("y", view_field([](const Simulation& s) -> auto& { return s.state().y; }))
      .def_property_readonly("vx", view_field([](const Simulation& s) -> auto& { return s.state().vx; }))
      .def_property_readonly("vy", view_field([](const Simulation& s) -> auto& { return s.state().vy; }))
      .def_property_readonly("omega", view_field([](const Simulation& s) -> auto& { return s.state().omega; }))
      .def_property_readonly("fx", view_field([](const Simulation& s) -> auto& { return s.force_x(); }))
      .def_property_readonly("fy", view_field([](const Simulation& s) -> auto& { return s.force_y(); }));
}

}  // namespace

void bind_simulation(py::module_& m) {
  bind_engine_view(m);
  py::class_<PySimulation>(m, "Simulation")
      .def(py::init(&PySimulation::create), py::arg("config"), py::arg("sets"),
           py::arg("start_from"), py::arg("threads"))
      .def_static("from_checkpoint", &PySimulation::from_checkpoint, py::arg("path"))
      .def("step", &PySimulation::step, py::arg("steps"))
      .def("checkpoint", &PySimulation::write_checkpoint, py::arg("path"))
      .def("write_state", &PySimulation::write_state, py::arg("path"), py::arg("grain_stress"))
      .def("set_state", &PySimulation::set_state, py::arg("positions"), py::arg("velocities"),
           py::arg("max_overlap"))
      .def("run", &PySimulation::run, py::arg("protocol"), py::arg("sets"), py::arg("out"),
           py::arg("force"), py::arg("quiet"), py::arg("stop_at_step"), py::arg("max_wall"),
           py::arg("operations"), py::arg("schedule"), py::arg("temporary_out") = false,
           py::arg("updaters") = py::none(), py::arg("custom_force") = py::none(),
           py::arg("log") = py::none(), py::arg("log_interval") = py::none())
      .def("view", [](py::object self) {
        return EngineView(self, self.cast<const PySimulation&>());
      })
      .def_readwrite("interrupt_checkpoint", &PySimulation::interrupt_checkpoint_)
      .def_property_readonly("positions", &PySimulation::positions)
      .def_property_readonly("velocities", &PySimulation::velocities)
      .def_property_readonly("forces", &PySimulation::forces)
      .def_property_readonly("ids", &PySimulation::ids)
      .def_property_readonly("species", &PySimulation::species)
      .def_property_readonly("diameters", &PySimulation::diameters)
      .def_property_readonly("phi", &PySimulation::phi)
      .def_property_readonly("fluid_velocity", &PySimulation::fluid_velocity)
      .def_property_readonly("fluctuation", &PySimulation::fluctuation)
      .def_property_readonly("grain_moments",
                             [](const PySimulation& s) { return moments_of(s.sim()); })
      .def_property_readonly("grain_pressure",
                             [](const PySimulation& s) { return grain_pressure_of(s.sim()); })
      .def_property("theta", &PySimulation::theta, &PySimulation::set_theta)
      .def_property_readonly("time", [](const PySimulation& s) { return s.sim().time(); })
      .def_property_readonly("step_count", [](const PySimulation& s) { return s.sim().step_count(); })
      .def_property_readonly("dt", [](const PySimulation& s) { return s.sim().model().dt; })
      .def_property_readonly("n", [](const PySimulation& s) { return s.state().size(); })
      .def_property_readonly("width", [](const PySimulation& s) { return s.state().width; })
      .def_property_readonly("threads", [](const PySimulation& s) { return s.sim().threads(); })
      .def_property_readonly("neighbor_list_builds",
                             [](const PySimulation& s) { return s.sim().neighbor_list().builds(); })
      .def_property_readonly("observables", &PySimulation::observables)
      .def_property_readonly("config", &PySimulation::config)
      .def("profile_csv", &PySimulation::profile_csv, py::arg("bin"))
      .def("surface_height", &PySimulation::surface);
}

}  // namespace shields::python
