// Standalone driver for `shields bench` while main.cpp does not register it yet; compiled by hand
// (see docs/performance.md). Usage: run_bench_standalone bench [--json] [--quick] [--case NAME]
#include <cstdio>
#include <exception>

#include "shields/cli/commands.hpp"
#include "shields/model/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"shields bench (standalone)"};
  app.require_subcommand(1);
  shields::cli::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const shields::cli::Exit& e) {
    return e.code;
  } catch (const shields::Error& e) {
    std::fprintf(stderr, "shields: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shields: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
