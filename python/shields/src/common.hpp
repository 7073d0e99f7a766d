#pragma once
// Shared pieces of the shields._core extension (pybind11): configurations from Python arguments
// and the signal dispositions around calls into the run and sweep code.
#include <csignal>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "shields/engine/simulation.hpp"

#include "shields/model/options.hpp"
#include "shields/model/params.hpp"
#include "shields/run/run.hpp"

namespace shields::python {

namespace py = pybind11;

// CONFIG.toml (or the defaults when empty) with `sets` applied in order, as `shields run --set`
// would: a str value is parsed like the command line's text; bool, int, float and lists of
// numbers are set as they are. Errors are shields::Error with the CLI's messages.
// Typed conversions of Python arguments for the library's checks (model/options.hpp): an int (or
// anything with __index__) within int64, or a float that is an exact integer; a real from an int
// or float. Anything else is an OptionError naming the argument.
std::int64_t integer_arg(const py::handle& value, const OptionName& name);
double real_arg(const py::handle& value, const OptionName& name);

ParamSet make_params(const std::optional<std::string>& config, const py::object& sets);
// `sets` applied to `params` as make_params applies them; `check(name)` (if given) after each.
void apply_sets(ParamSet& params, const py::object& sets,
                const std::function<void(const std::string&)>& check);

// The options of a run from Python (shields.run, Simulation.run): the CLI's, checked by the
// library; a blow-up throws NumericalError. log_interval: None (the CLI's default) or a number.
RunOptions run_options(const std::string& out, bool force, bool quiet,
                       const py::object& stop_at_step, const py::object& max_wall,
                       const py::object& log_interval);
// run(opt) with the GIL released and Python's signal dispositions kept, `operations` ((every,
// callable) pairs or None) and `schedule` ((every, callable) or None) added to `opt` as the run
// loop's operations and Θ schedule (docs/python.md): shields.run, resume and Simulation.run. An
// exception in a callable stops the run and is raised again once the run has returned.
// `updaters` ((every, callable) pairs: a writable RunState), `force` (an (n, 2) array, or
// (every, callable)) and `log` ({name: callable}) are the run's updaters, custom force and logged
// quantities (docs/python.md, "Operations that act").
int run_with_callbacks(RunOptions opt, const py::object& operations, const py::object& schedule,
                       const std::function<int(const RunOptions&)>& run,
                       const py::object& updaters = py::none(),
                       const py::object& force = py::none(), const py::object& log = py::none());

// Saves the dispositions of SIGINT, SIGTERM and SIGHUP and restores them on destruction: the run code
// installs its own handlers (a first signal checkpoints and stops), which must not outlive the
// call in an interpreter.
class SignalDispositions {
 public:
  SignalDispositions();
  ~SignalDispositions();
  SignalDispositions(const SignalDispositions&) = delete;
  SignalDispositions& operator=(const SignalDispositions&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {}, old_hup_ {};
};

// Python's own pending interrupts, for RunOptions::poll_interrupt and SweepOptions::poll_interrupt:
// PyErr_CheckSignals with the GIL (it runs the handlers on the main thread only), so that
// _thread.interrupt_main() (an IDE's Ctrl-C) or a signal Python's handler caught stops a run or a
// sweep as SIGINT does. Returns SIGINT when a handler raised (the exception is dropped: the call
// raises KeyboardInterrupt once the run has checkpointed), else 0.
int poll_python_interrupt();

void bind_simulation(py::module_& m);

// The bed's arrays as numpy arrays (copies), rows in grain-id order (simulation.cpp).
using Array = py::array_t<double>;
Array pairs_of(const Simulation& sim, const std::vector<double>& a, const std::vector<double>& b);
Array positions_of(const Simulation& sim);
Array velocities_of(const Simulation& sim);
py::array_t<std::int64_t> ids_of(const Simulation& sim);
Array diameters_of(const Simulation& sim);
Array phi_of(Simulation& sim);
py::dict observables_of(const Simulation& sim);
// Each grain's force-moment tensor M^i as (n, 2, 2) (M[k, a, b]: a, b in x, y) and its pressure
// -tr(M^i)/2 as (n,), rows in grain-id order (docs/model.md §5).
Array moments_of(const Simulation& sim);
Array grain_pressure_of(const Simulation& sim);
// A per-grain array of the engine (internal order) in grain-id order.
Array column_of_state(const Simulation& sim, const std::vector<double>& v);

}  // namespace shields::python
