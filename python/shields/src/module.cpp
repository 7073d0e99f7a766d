// shields._core: the C++ library's entry points for the Python package (python/shields/*.py wraps
// them: DataFrames, exceptions, paths). Nothing here computes anything the library does not.
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "common.hpp"
#include "shields/analysis/sweep_analysis.hpp"
#include "shields/base/error.hpp"
#include "shields/model/model.hpp"
#include "shields/run/run.hpp"
#include "shields/run/run_setup.hpp"
#include "shields/run/signals.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/sweep.hpp"
#include "shields/trajectory/run_frames.hpp"
#include "shields/version.hpp"

namespace shields::python {

namespace {

ParamValue to_param_value(const py::handle& v, const std::string& name) {
  const OptionName option{name, ""};
  const bool text = py::isinstance<py::str>(v) || py::isinstance<py::bytes>(v);
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  // A numpy array (a 0-d one is one number), list or tuple of numbers.
  const bool scalar_array = py::hasattr(v, "ndim") && py::int_(v.attr("ndim")).cast<int>() == 0;
  if (!text && !scalar_array && (py::isinstance<py::sequence>(v) || py::hasattr(v, "__array__"))) {
    const py::object seq = py::hasattr(v, "tolist") ? v.attr("tolist")()
                                                    : py::reinterpret_borrow<py::object>(v);
    std::vector<double> list;
    for (auto item : py::iterable(seq)) list.push_back(real_arg(item, option));
    return list;
  }
  if (!text && py::isinstance<py::float_>(v)) return real_arg(v, option);
  if (!text && py::hasattr(v, "__index__") && !scalar_array) return integer_arg(v, option);
  if (!text && (py::hasattr(v, "__float__") || scalar_array)) return real_arg(v, option);
  throw Error("set: " + name + ": cannot use a Python " +
              std::string(py::str(v.get_type().attr("__name__"))) + " as a parameter value");
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// One trajectory frame as a dict of numpy arrays (fx, fy and omega only where the run wrote them).
py::dict frame_dict(const trajectory::Frame& f) {
  py::dict d;
  d["step"] = f.step;
  d["time"] = f.time;
  d["theta"] = f.theta;
  d["width"] = f.width;
  d["id"] = to_array(f.id);
  d["x"] = to_array(f.x);
  d["y"] = to_array(f.y);
  d["vx"] = to_array(f.vx);
  d["vy"] = to_array(f.vy);
  d["diameter"] = to_array(f.diameter);
  d["phi"] = to_array(f.phi);
  if (trajectory::has_forces(f)) d["fx"] = to_array(f.fx), d["fy"] = to_array(f.fy);
  if (trajectory::has_spin(f)) d["omega"] = to_array(f.omega);
  if (!f.species.empty()) d["species"] = to_array(f.species);
  if (trajectory::has_moment(f)) {  // output.grain_stress: M^i as (n, 2, 2) and p_i
    py::array_t<double> m({static_cast<py::ssize_t>(f.x.size()), py::ssize_t{2}, py::ssize_t{2}});
    std::copy(f.moment.begin(), f.moment.end(), m.mutable_data());
    d["moment"] = m;
    std::vector<double> p(f.x.size());
    for (std::size_t k = 0; k < p.size(); ++k) p[k] = trajectory::grain_pressure(f, k);
    d["pressure"] = to_array(p);
  }
  return d;
}

py::dict spec_dict(const ParamSpec& p) {
  py::dict d;
  d["name"] = p.name();
  d["section"] = p.section;
  d["key"] = p.key;
  d["kind"] = kind_name(p.kind);
  d["default"] = format_value(p.default_value);
  d["unit"] = p.unit;
  d["range"] = p.range_text();
  d["doc"] = p.doc;
  d["reference"] = p.reference;
  return d;
}

}  // namespace

RunOptions run_options(const std::string& out, bool force, bool quiet, const py::object& stop_at_step,
                       const py::object& max_wall, const py::object& log_interval) {
  RunOptions opt;
  opt.out = out;
  opt.force = force;
  opt.quiet = quiet;
  // Checked by start_run and resume_run (model/options.hpp), as the CLI's options are.
  if (!stop_at_step.is_none()) opt.stop_at_step = integer_arg(stop_at_step, opt_stop_at_step);
  if (!max_wall.is_none()) opt.max_wall_seconds = real_arg(max_wall, opt_max_wall);
  if (!log_interval.is_none()) opt.log_interval = real_arg(log_interval, opt_log_interval);
  opt.throw_numerical = true;  // NumericalError with its message, not status 4
  return opt;
}

namespace {

// The bed as an operation sees it during a run (RunOperation, run/run.hpp): valid during
// the call only, since the run goes on after it. An updater's (RunUpdater) may change the bed
// through its RunContext (docs/python.md, "Operations that act").
class RunState {
 public:
  explicit RunState(Simulation& sim, RunContext* context = nullptr)
      : sim_(&sim), context_(context) {}
  Simulation& sim() const {
    if (!sim_) throw Error("a RunState is valid only during the call of its operation");
    return *sim_;
  }
  void invalidate() { sim_ = nullptr, context_ = nullptr; }
  // positions, velocities: (n, 2); omega: (n,); theta: a number; None: unchanged.
  void set(const py::object& positions, const py::object& velocities, const py::object& omega,
           const py::object& theta) {
    sim();
    if (!context_)
      throw Error("this operation sees the bed and may not change it: give it as "
                  "updaters=[(every, fn)] to change the state (docs/python.md)");
    StateChange c;
    pairs(positions, "positions", c.x, c.y);
    pairs(velocities, "velocities", c.vx, c.vy);
    if (!omega.is_none()) {
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(omega);
      if (!a || a.ndim() != 1) throw Error("updater: omega must be an (n,) array of numbers");
      c.omega.assign(a.data(), a.data() + a.size());
    }
    if (!theta.is_none()) c.theta = real_arg(theta, {"updater: theta", ""});
    py::gil_scoped_release release;
    context_->change_state(c);
  }

 private:
  static void pairs(const py::object& v, const char* what, std::vector<double>& a,
                    std::vector<double>& b) {
    if (v.is_none()) return;
    const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
    if (!arr || arr.ndim() != 2 || arr.shape(1) != 2)
      throw Error(std::string("updater: ") + what + " must be an (n, 2) array of numbers");
    const auto r = arr.unchecked<2>();
    for (py::ssize_t k = 0; k < arr.shape(0); ++k) a.push_back(r(k, 0)), b.push_back(r(k, 1));
  }
  Simulation* sim_;
  RunContext* context_;
};

// fn(RunState of `sim`), with the GIL held: its result, or nullopt with the exception kept in
// `error`. The RunState is owned by Python (fn may keep it) and made invalid after the call.
std::optional<py::object> call_with_state(const py::object& fn, Simulation& sim,
                                          std::exception_ptr& error,
                                          RunContext* context = nullptr) {
  py::object view = py::cast(RunState(sim, context));
  RunState& state = view.cast<RunState&>();
  try {
    py::object r = fn(view);
    state.invalidate();
    return r;
  } catch (...) {
    state.invalidate();
    error = std::current_exception();
    return std::nullopt;
  }
}

// (every, callable) pairs (operations, updaters): the interval checked, each callable shared.
std::vector<std::pair<std::int64_t, std::shared_ptr<py::object>>> every_callable_pairs(
    const py::object& items, const char* what) {
  std::vector<std::pair<std::int64_t, std::shared_ptr<py::object>>> out;
  if (items.is_none()) return out;
  for (const py::handle item : py::iterable(items)) {
    const auto pair = py::reinterpret_borrow<py::object>(item);
    if (!py::isinstance<py::tuple>(pair) && !py::isinstance<py::list>(pair))
      throw OptionError(std::string(what) + ": give (every, callable) pairs");
    const py::sequence seq = pair;
    if (seq.size() != 2 || !PyCallable_Check(seq[1].ptr()))
      throw OptionError(std::string(what) + ": give (every, callable) pairs");
    const std::int64_t every = check_operation_interval(integer_arg(seq[0], opt_operation_every));
    // copied without the GIL: shared, not a new ref
    out.emplace_back(every, std::make_shared<py::object>(seq[1]));
  }
  return out;
}

// What an operation's or updater's call returned: None or a true value goes on; False, or an
// exception (nullopt), stops the run.
bool goes_on(const std::optional<py::object>& r) {
  return r && (r->is_none() || py::bool_(*r).cast<bool>());
}

// operations: an iterable of (every, callable) pairs. Each callable gets a RunState; None or a
// true value goes on, False stops the run with a checkpoint (exit 3). An exception stops it the
// same way and is raised again when the run has returned (`error`).
std::vector<RunOperation> run_operations(const py::object& operations,
                                         const std::shared_ptr<std::exception_ptr>& error) {
  std::vector<RunOperation> ops;
  for (auto& [every, fn] : every_callable_pairs(operations, "operations"))
    ops.push_back({every, [fn, error](Simulation& sim) {
                     py::gil_scoped_acquire gil;
                     return goes_on(call_with_state(*fn, sim, *error));
                   }});
  return ops;
}

// updaters: as operations, with a RunState that may change the bed (RunState::set).
std::vector<RunUpdater> run_updaters(const py::object& updaters,
                                     const std::shared_ptr<std::exception_ptr>& error) {
  std::vector<RunUpdater> ups;
  for (auto& [every, fn] : every_callable_pairs(updaters, "updaters"))
    ups.push_back({every, [fn, error](RunContext& context) {
                     py::gil_scoped_acquire gil;
                     return goes_on(call_with_state(*fn, context.sim(), *error, &context));
                   }});
  return ups;
}

// An (n, 2) array of finite numbers as (fx, fy) (the custom force, docs/python.md).
std::pair<std::vector<double>, std::vector<double>> force_pairs(const py::handle& v) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  if (!a || a.ndim() != 2 || a.shape(1) != 2)
    throw OptionError("custom_force: give an (n, 2) array of numbers (fx, fy of each grain, rows in "
                      "grain-id order), or (every, callable) returning one");
  std::pair<std::vector<double>, std::vector<double>> f;
  const auto r = a.unchecked<2>();
  for (py::ssize_t k = 0; k < a.shape(0); ++k) {
    if (!std::isfinite(r(k, 0)) || !std::isfinite(r(k, 1)))
      throw OptionError("custom_force: row " + std::to_string(k) + " is not finite");
    f.first.push_back(r(k, 0)), f.second.push_back(r(k, 1));
  }
  return f;
}

// custom_force: None, an (n, 2) array (constant) or (every, callable) returning one before the first
// step and after every every-th step. A callable's exception stops the run with a checkpoint
// (through an operation at its interval) and is raised again (`error`).
void set_custom_force(RunOptions& opt, const py::object& force,
                      const std::shared_ptr<std::exception_ptr>& error) {
  if (force.is_none()) return;
  CustomForce f;
  const bool pair = (py::isinstance<py::tuple>(force) || py::isinstance<py::list>(force)) &&
                    py::len(force) == 2 && PyCallable_Check(py::sequence(force)[1].ptr());
  if (!pair) {
    auto values = std::make_shared<std::pair<std::vector<double>, std::vector<double>>>(
        force_pairs(force));
    f.array = true;
    f.refresh = [values](Simulation&) { return *values; };
    opt.custom_force = std::move(f);
    return;
  }
  const py::sequence seq = force;
  f.every = check_operation_interval(integer_arg(seq[0], {"custom_force (every)", ""}));
  auto fn = std::make_shared<py::object>(seq[1]);
  f.refresh = [fn, error](Simulation& sim) -> std::pair<std::vector<double>, std::vector<double>> {
    if (*error) return {};
    py::gil_scoped_acquire gil;
    const auto r = call_with_state(*fn, sim, *error);
    if (!r) return {};
    try {
      return force_pairs(*r);
    } catch (...) {
      *error = std::current_exception();
      return {};
    }
  };
  opt.custom_force = std::move(f);
  opt.operations.push_back({opt.custom_force->every, [error](Simulation&) { return !*error; }});
}

// log: None or {name: callable}: each callable gets a RunState at every row of timeseries.csv
// and returns a number. An exception ends the run there (its last checkpoint kept) and is raised
// again (`error`).
std::vector<LoggedQuantity> logged_quantities(const py::object& log,
                                              const std::shared_ptr<std::exception_ptr>& error) {
  std::vector<LoggedQuantity> out;
  if (log.is_none()) return out;
  if (!py::isinstance<py::dict>(log)) throw OptionError("log: give {name: callable}");
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(log)) {
    if (!py::isinstance<py::str>(key) || !PyCallable_Check(value.ptr()))
      throw OptionError("log: give {name: callable}, names str");
    const std::string name = key.cast<std::string>();
    auto fn = std::make_shared<py::object>(py::reinterpret_borrow<py::object>(value));
    out.push_back({name, [fn, error, name](Simulation& sim) {
                     py::gil_scoped_acquire gil;
                     const auto r = call_with_state(*fn, sim, *error);
                     if (r) {
                       try {
                         return real_arg(*r, {"log: " + name, ""});
                       } catch (...) {
                         *error = std::current_exception();
                       }
                     }
                     throw Error("log: the quantity '" + name + "' failed");
                   }});
  }
  return out;
}

// schedule: None or (every, callable): the callable gets a RunState after every every-th step and
// returns None (Θ unchanged) or the Θ of the next steps. An exception stops the run with a
// checkpoint (through an operation at the same interval) and is raised again (`error`).
void set_schedule(RunOptions& opt, const py::object& schedule,
                  const std::shared_ptr<std::exception_ptr>& error) {
  if (schedule.is_none()) return;
  if (!py::isinstance<py::tuple>(schedule) && !py::isinstance<py::list>(schedule))
    throw OptionError("schedule: give (every, callable)");
  const py::sequence seq = schedule;
  if (seq.size() != 2 || !PyCallable_Check(seq[1].ptr()))
    throw OptionError("schedule: give (every, callable)");
  opt.schedule_every = check_operation_interval(integer_arg(seq[0], opt_operation_every));
  auto fn = std::make_shared<py::object>(seq[1]);
  opt.theta_schedule = [fn, error](Simulation& sim) -> std::optional<double> {
    if (*error) return std::nullopt;
    py::gil_scoped_acquire gil;
    const auto theta = call_with_state(*fn, sim, *error);
    if (!theta || theta->is_none()) return std::nullopt;
    return real_arg(*theta, opt_schedule);
  };
  opt.operations.push_back({opt.schedule_every, [error](Simulation&) { return !*error; }});
}

}  // namespace

std::int64_t integer_arg(const py::handle& value, const OptionName& name) {
  const std::string type = py::str(value.get_type().attr("__name__"));
  if (py::isinstance<py::bool_>(value))
    option_error(name, py::str(value).cast<std::string>(), "not an integer (a bool)");
  if (py::isinstance<py::float_>(value)) return integral_value(value.cast<double>(), name);
  if (!py::hasattr(value, "__index__") || py::isinstance<py::str>(value))
    option_error(name, py::repr(value).cast<std::string>(),
                 "not an integer (a Python " + type + ")");
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0)
    option_error(name, py::repr(i).cast<std::string>(), "out of range (a 64-bit integer)");
  return static_cast<std::int64_t>(v);
}

double real_arg(const py::handle& value, const OptionName& name) {
  const std::string type = py::str(value.get_type().attr("__name__"));
  if (py::isinstance<py::bool_>(value) || py::isinstance<py::str>(value) ||
      !(py::hasattr(value, "__float__") || py::hasattr(value, "__index__")))
    option_error(name, py::repr(value).cast<std::string>(), "not a number (a Python " + type + ")");
  const double v = PyFloat_AsDouble(value.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    option_error(name, py::repr(value).cast<std::string>(), "out of range of a double");
  }
  return v;
}

void apply_sets(ParamSet& params, const py::object& sets,
                const std::function<void(const std::string&)>& check) {
  if (sets.is_none()) return;
  py::iterable items = py::hasattr(sets, "items") ? py::iterable(sets.attr("items")()) : sets;
  for (auto item : items) {
    auto pair = item.cast<py::tuple>();
    if (pair.size() != 2) throw Error("set: expected (name, value) pairs");
    const std::string name = py::str(pair[0]);
    try {
      if (py::isinstance<py::str>(pair[1]))
        params.set_from_assignment(name + "=" + pair[1].cast<std::string>());
      else
        params.set(name, to_param_value(pair[1], name), "set");
    } catch (const Error& e) {
      // The library's messages name the command line's --set: here it is the argument set=.
      const std::string what = e.what();
      throw Error(what.rfind("--set", 0) == 0 ? what.substr(2) : what);
    }
    if (check) check(name);
  }
}

ParamSet make_params(const std::optional<std::string>& config, const py::object& sets) {
  ParamSet params = config && !config->empty() ? ParamSet::from_toml_file(*config) : ParamSet();
  apply_sets(params, sets, {});
  return params;
}

int poll_python_interrupt() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() == 0) return 0;
  PyErr_Clear();
  return SIGINT;
}

SignalDispositions::SignalDispositions() {
  sigaction(SIGINT, nullptr, &old_int_);
  sigaction(SIGTERM, nullptr, &old_term_);
  sigaction(SIGHUP, nullptr, &old_hup_);
}
SignalDispositions::~SignalDispositions() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGHUP, &old_hup_, nullptr);
}

// The RunState that operations see (run_operations above).
static void bind_run_state(py::module_& m) {
  py::class_<RunState>(m, "RunState")
      .def_property_readonly("step", [](const RunState& s) { return s.sim().step_count(); })
      .def_property_readonly("time", [](const RunState& s) { return s.sim().time(); })
      .def_property("theta", [](const RunState& s) { return s.sim().theta(); },
                    [](RunState& s, const py::object& v) { s.set(py::none(), py::none(), py::none(), v); })
      .def_property("positions", [](const RunState& s) { return positions_of(s.sim()); },
                    [](RunState& s, const py::object& v) { s.set(v, py::none(), py::none(), py::none()); })
      .def_property("velocities", [](const RunState& s) { return velocities_of(s.sim()); },
                    [](RunState& s, const py::object& v) { s.set(py::none(), v, py::none(), py::none()); })
      .def_property("omega", [](const RunState& s) {
                      return column_of_state(s.sim(), s.sim().state().omega);
                    },
                    [](RunState& s, const py::object& v) { s.set(py::none(), py::none(), v, py::none()); })
      .def("set", &RunState::set, py::arg("positions") = py::none(),
           py::arg("velocities") = py::none(), py::arg("omega") = py::none(),
           py::arg("theta") = py::none())
      .def_property_readonly("ids", [](const RunState& s) { return ids_of(s.sim()); })
      .def_property_readonly("diameters", [](const RunState& s) { return diameters_of(s.sim()); })
      .def_property_readonly("phi", [](const RunState& s) { return phi_of(s.sim()); })
      .def_property_readonly("observables", [](const RunState& s) { return observables_of(s.sim()); })
      .def_property_readonly("grain_moments", [](const RunState& s) { return moments_of(s.sim()); })
      .def_property_readonly("grain_pressure",
                             [](const RunState& s) { return grain_pressure_of(s.sim()); });
}

int run_with_callbacks(RunOptions opt, const py::object& operations, const py::object& schedule,
                       const std::function<int(const RunOptions&)>& run, const py::object& updaters,
                       const py::object& force, const py::object& log) {
  auto error = std::make_shared<std::exception_ptr>();
  opt.operations = run_operations(operations, error);
  opt.updaters = run_updaters(updaters, error);
  opt.logged = logged_quantities(log, error);
  set_custom_force(opt, force, error);
  set_schedule(opt, schedule, error);
  opt.poll_interrupt = poll_python_interrupt;
  int code = 0;
  try {
    py::gil_scoped_release release;
    SignalDispositions keep;
    clear_stop_signal();  // a signal of an earlier call in this interpreter is not this run's
    code = run(opt);
  } catch (...) {
    if (*error) std::rethrow_exception(*error);  // a callable's, which ended the run
    throw;
  }
  if (*error) std::rethrow_exception(*error);
  return code;
}

// shields.run and shields.resume (python/shields/__init__.py wraps them).
static void bind_runs(py::module_& m) {
  m.def("run", [](std::optional<std::string> config, py::object sets, const std::string& out,
                  bool force, bool quiet, py::object stop_at_step, py::object max_wall,
                  py::object operations, py::object schedule, py::object updaters,
                  py::object custom_force, py::object log, py::object log_interval) {
    ParamSet params = make_params(config, sets);
    return run_with_callbacks(
        run_options(out, force, quiet, stop_at_step, max_wall, log_interval), operations, schedule,
        [&](const RunOptions& opt) { return start_run(std::move(params), opt); }, updaters,
        custom_force, log);
  }, py::arg("config"), py::arg("sets"), py::arg("out"), py::arg("force"), py::arg("quiet"),
     py::arg("stop_at_step"), py::arg("max_wall"), py::arg("operations"), py::arg("schedule"),
     py::arg("updaters") = py::none(), py::arg("custom_force") = py::none(),
     py::arg("log") = py::none(), py::arg("log_interval") = py::none());
  m.def("resume", [](const std::string& out, bool quiet, py::object stop_at_step,
                     py::object max_wall, py::object schedule, py::object operations,
                     py::object updaters, py::object custom_force, py::object log,
                     py::object log_interval) {
    return run_with_callbacks(
        run_options(out, false, quiet, stop_at_step, max_wall, log_interval), operations, schedule,
        [](const RunOptions& opt) { return resume_run(opt); }, updaters, custom_force, log);
  }, py::arg("out"), py::arg("quiet"), py::arg("stop_at_step"), py::arg("max_wall"),
     py::arg("schedule"), py::arg("operations") = py::none(), py::arg("updaters") = py::none(),
     py::arg("custom_force") = py::none(), py::arg("log") = py::none(),
     py::arg("log_interval") = py::none());
}

PYBIND11_MODULE(_core, m) {
  m.doc() = "The compiled core of the shields package (use `import shields`).";
  m.attr("version") = version;
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<NumericalError> numerical(m, "NumericalError", error.ptr());
  // Raised as shields.Error and shields.NumericalError (python/shields/__init__.py): so named in
  // tracebacks, not shields._core.Error.
  error.attr("__module__") = "shields";
  numerical.attr("__module__") = "shields";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const NumericalError& e) {
      numerical(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });

  m.def("params", [] {
    py::list rows;
    for (const auto& p : parameter_table()) rows.append(spec_dict(p));
    return rows;
  });
  m.def("resolved_config", [](std::optional<std::string> config, py::object sets) {
    return make_params(config, sets).to_toml();
  }, py::arg("config"), py::arg("sets"));
  bind_run_state(m);
  bind_runs(m);
  // Options not given keep the library's defaults (those of `shields sweep`); never MPI.
  m.def("sweep", [](const std::string& plan, const std::string& out, const std::string& executable,
                    const py::dict& options, const std::string& command_line) {
    sweep::SweepOptions opt;
    opt.plan = plan;
    opt.out = out;
    opt.executable = executable;
    // Checked by run_sweep (model/options.hpp), as the CLI's options are.
    if (options.contains("jobs")) opt.jobs = integer_arg(options["jobs"], opt_jobs);
    if (options.contains("threads_per_run"))
      opt.threads_per_run = static_cast<int>(
          check_threads(integer_arg(options["threads_per_run"], opt_threads_per_run)));
    if (options.contains("retry_failed")) opt.retry_failed = options["retry_failed"].cast<bool>();
    if (options.contains("quiet")) opt.quiet = options["quiet"].cast<bool>();
    if (options.contains("progress_interval"))
      opt.progress_interval = real_arg(options["progress_interval"], opt_progress_interval);
    opt.mpi = sweep::MpiMode::Off;
    opt.command_line = command_line;
    opt.poll_interrupt = poll_python_interrupt;
    py::gil_scoped_release release;
    SignalDispositions keep;
    return sweep::run_sweep(opt);
  }, py::arg("plan"), py::arg("out"), py::arg("executable"), py::arg("options"),
     py::arg("command_line"));
  m.def("catalog_csv", [](const std::string& dir, bool all_columns) {
    std::ostringstream os;
    sweep::export_csv(dir, os, all_columns);
    return os.str();
  }, py::arg("dir"), py::arg("all_columns"));
  m.def("catalog_summary", [](const std::string& dir) { return sweep::catalog_summary(dir); },
        py::arg("dir"));
  m.def("trajectory_frame_count", [](const std::string& dir) { return trajectory::any_frame_count(dir); },
        py::arg("dir"));
  m.def("trajectory_no_frames_reason", [](const std::string&) {
    return std::string("it has no trajectory: run it with output.trajectory_interval > 0");
  }, py::arg("dir"));
  m.def("trajectory_frame", [](const std::string& dir, std::size_t index) {
    trajectory::Frame f = trajectory::read_any_frame(dir, index);
    // A LAMMPS dump has no time: the engine's step x dt of the run's configuration, if there.
    const std::filesystem::path config = std::filesystem::path(dir) / "config.toml";
    if (std::isnan(f.time) && std::filesystem::exists(config))
      f.time = static_cast<double>(f.step) * Model::from_params(ParamSet::from_toml_file(config)).dt;
    return frame_dict(f);
  }, py::arg("dir"), py::arg("index"));
  // Options not given keep the library's defaults (those of `shields analyze`).
  m.def("analyze", [](const std::vector<std::string>& dirs, const std::string& out,
                      const py::dict& options) {
    std::vector<std::filesystem::path> paths(dirs.begin(), dirs.end());
    check_distinct_directories(paths);  // model/options.hpp, as `shields analyze` checks them
    for (const auto& dir : paths) sweep::check_catalog_for_reading(dir);  // as `shields analyze`
    analysis::SweepAnalysisOptions opt;
    if (options.contains("n_boot")) opt.n_boot = options["n_boot"].cast<std::size_t>();
    if (options.contains("seed")) opt.seed = options["seed"].cast<std::uint64_t>();
    if (options.contains("confidence"))
      opt.confidence = check_confidence(real_arg(options["confidence"], opt_confidence));
    if (options.contains("flow_times")) opt.flow_times = options["flow_times"].cast<std::size_t>();
    if (options.contains("depth_bin")) opt.depth_bin = options["depth_bin"].cast<double>();
    analysis::SweepAnalysisResult res;
    {
      py::gil_scoped_release release;
      try {
        res = analysis::analyze_sweeps(paths, out, opt);
      } catch (const Error&) {
        throw;
      } catch (const std::runtime_error& e) {
        throw Error(e.what());  // as `shields analyze` reports it
      }
    }
    py::dict d;
    d["runs"] = res.runs;
    d["files"] = res.files;
    d["lines"] = res.lines;
    return d;
  }, py::arg("dirs"), py::arg("out"), py::arg("options"));
  bind_simulation(m);
}

}  // namespace shields::python
