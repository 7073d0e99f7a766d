#pragma once
// Shared pieces of the shields._core extension (pybind11): configurations from Python arguments
// and the signal dispositions around calls into the run and sweep code.
#include <csignal>
#include <optional>
#include <string>

#include <pybind11/pybind11.h>

#include "shields/model/options.hpp"
#include "shields/model/params.hpp"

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

void bind_simulation(py::module_& m);

}  // namespace shields::python
