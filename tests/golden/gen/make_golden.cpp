// make_golden DIR [--new-bed]: rewrites the golden files of tests/golden/golden.hpp in DIR from the
// engine as it is now (a deliberate act: review the diff). --new-bed also settles a new input bed.
#include <cstdio>
#include <cstring>

#include "../golden.hpp"

using namespace shields;

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || (argc == 3 && std::strcmp(argv[2], "--new-bed") != 0)) {
    std::fprintf(stderr, "usage: make_golden DIR [--new-bed]\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const auto bed_path = dir / "dense_bed.txt";
  if (argc == 3 || !std::filesystem::exists(bed_path))
    test::write_text(bed_path, golden::format_table(golden::state_table(golden::settle_bed())));
  const State bed = golden::table_state(golden::read_table(bed_path));
  for (const auto& c : golden::cases()) {
    test::write_text(dir / (c.name + ".txt"), golden::format_table(c.make(bed)));
    std::printf("%s\n", c.name.c_str());
  }
  return 0;
}
