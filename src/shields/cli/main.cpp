// The `shields` command: subcommands are registered from cli/cmd_*.cpp.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>

#include "shields/cli/commands.hpp"
#include "shields/base/error.hpp"
#include "shields/run/run.hpp"
#include "shields/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"shields: onset and cessation of sediment transport in a sheared granular bed"};
  app.set_version_flag("--version", shields::version);
  app.require_subcommand(1);
  shields::cli::add_run_command(app);
  shields::cli::add_params_command(app);
  shields::cli::add_plan_command(app);
  shields::cli::add_sweep_command(app);
  shields::cli::add_catalog_command(app);
  shields::cli::add_bench_command(app);
  shields::cli::add_render_command(app);
  shields::cli::add_analyze_command(app);
  shields::cli::add_reproduce_command(app);
  shields::cli::add_schema_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? shields::exit_ok : shields::exit_bad_input;
  } catch (const shields::cli::Exit& e) {
    return e.code;
  } catch (const shields::NumericalError& e) {
    std::fprintf(stderr, "shields: error: %s\n", e.what());
    return shields::exit_numerical;
  } catch (const shields::IoError& e) {
    std::fprintf(stderr, "shields: I/O failure: %s\n", e.what());
    return shields::exit_io_failure;
  } catch (const shields::Error& e) {
    std::fprintf(stderr, "shields: error: %s\n", e.what());
    return shields::exit_bad_input;
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "shields: I/O failure: %s\n", e.what());
    return shields::exit_io_failure;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "shields: out of memory\n");
    return shields::exit_out_of_memory;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shields: internal error: %s\n", e.what());
    return shields::exit_internal_error;
  }
  return shields::exit_ok;
}
