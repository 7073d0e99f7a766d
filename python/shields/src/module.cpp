// shields._core: the C++ library's entry points for the Python package (python/shields/*.py wraps
// them: DataFrames, exceptions, paths). Nothing here computes anything the library does not.
#include <sstream>
#include <stdexcept>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "common.hpp"
#include "shields/analysis/sweep_analysis.hpp"
#include "shields/model/error.hpp"
#include "shields/protocols/run.hpp"
#include "shields/protocols/run_setup.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/sweep.hpp"
#include "shields/version.hpp"

namespace shields::python {

namespace {

ParamValue to_param_value(const py::handle& v, const std::string& name) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::int_>(v)) return v.cast<std::int64_t>();
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::hasattr(v, "__index__") && !py::isinstance<py::str>(v)) return v.cast<std::int64_t>();
  if (py::hasattr(v, "__float__") && !py::isinstance<py::str>(v) &&
      !py::isinstance<py::sequence>(v))
    return v.cast<double>();
  if (py::isinstance<py::sequence>(v) && !py::isinstance<py::str>(v)) {
    std::vector<double> list;
    for (auto item : v.cast<py::sequence>()) list.push_back(item.cast<double>());
    return list;
  }
  throw Error("--set: " + name + ": cannot use a Python " +
              std::string(py::str(v.get_type().attr("__name__"))) + " as a parameter value");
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

RunOptions run_options(const std::string& out, bool force, bool quiet, std::int64_t stop_at_step,
                       double max_wall) {
  RunOptions opt;
  opt.out = out;
  opt.force = force;
  opt.quiet = quiet;
  opt.stop_at_step = stop_at_step;
  opt.max_wall_seconds = max_wall;
  opt.throw_numerical = true;  // NumericalError with its message, not status 4
  return opt;
}

}  // namespace

ParamSet make_params(const std::optional<std::string>& config, const py::object& sets) {
  ParamSet params = config && !config->empty() ? ParamSet::from_toml_file(*config) : ParamSet();
  if (sets.is_none()) return params;
  py::iterable items = py::hasattr(sets, "items") ? py::iterable(sets.attr("items")()) : sets;
  for (auto item : items) {
    auto pair = item.cast<py::tuple>();
    if (pair.size() != 2) throw Error("set: expected (name, value) pairs");
    const std::string name = py::str(pair[0]);
    if (py::isinstance<py::str>(pair[1]))
      params.set_from_assignment(name + "=" + pair[1].cast<std::string>());
    else
      params.set(name, to_param_value(pair[1], name), "--set");
  }
  return params;
}

SignalDispositions::SignalDispositions() {
  sigaction(SIGINT, nullptr, &old_int_);
  sigaction(SIGTERM, nullptr, &old_term_);
}
SignalDispositions::~SignalDispositions() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

PYBIND11_MODULE(_core, m) {
  m.doc() = "The compiled core of the shields package (use `import shields`).";
  m.attr("version") = version;
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<NumericalError> numerical(m, "NumericalError", error.ptr());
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
  });
  m.def("run", [](std::optional<std::string> config, py::object sets, const std::string& out,
                  bool force, bool quiet, std::int64_t stop_at_step, double max_wall) {
    ParamSet params = make_params(config, sets);
    const RunOptions opt = run_options(out, force, quiet, stop_at_step, max_wall);
    py::gil_scoped_release release;
    SignalDispositions keep;
    return start_run(std::move(params), opt);
  });
  m.def("resume", [](const std::string& out, bool quiet, std::int64_t stop_at_step,
                     double max_wall) {
    const RunOptions opt = run_options(out, false, quiet, stop_at_step, max_wall);
    py::gil_scoped_release release;
    SignalDispositions keep;
    return resume_run(opt);
  });
  // Options not given keep the library's defaults (those of `shields sweep`); never MPI.
  m.def("sweep", [](const std::string& plan, const std::string& out, const std::string& executable,
                    const py::dict& options, const std::string& command_line) {
    sweep::SweepOptions opt;
    opt.plan = plan;
    opt.out = out;
    opt.executable = executable;
    if (options.contains("jobs")) opt.jobs = options["jobs"].cast<int>();
    if (options.contains("threads_per_run"))
      opt.threads_per_run = options["threads_per_run"].cast<int>();
    if (options.contains("retry_failed")) opt.retry_failed = options["retry_failed"].cast<bool>();
    if (options.contains("quiet")) opt.quiet = options["quiet"].cast<bool>();
    if (options.contains("progress_interval"))
      opt.progress_interval = options["progress_interval"].cast<double>();
    opt.mpi = sweep::MpiMode::Off;
    opt.command_line = command_line;
    py::gil_scoped_release release;
    SignalDispositions keep;
    return sweep::run_sweep(opt);
  });
  m.def("catalog_csv", [](const std::string& dir, bool all_columns) {
    std::ostringstream os;
    sweep::export_csv(dir, os, all_columns);
    return os.str();
  });
  m.def("catalog_summary", [](const std::string& dir) { return sweep::catalog_summary(dir); });
  // Options not given keep the library's defaults (those of `shields analyze`).
  m.def("analyze", [](const std::vector<std::string>& dirs, const std::string& out,
                      const py::dict& options) {
    std::vector<std::filesystem::path> paths(dirs.begin(), dirs.end());
    analysis::SweepAnalysisOptions opt;
    if (options.contains("n_boot")) opt.n_boot = options["n_boot"].cast<std::size_t>();
    if (options.contains("seed")) opt.seed = options["seed"].cast<std::uint64_t>();
    if (options.contains("confidence")) opt.confidence = options["confidence"].cast<double>();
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
  });
  bind_simulation(m);
}

}  // namespace shields::python
