// make_golden DIR [--new-bed | --missing]: rewrites the golden files of tests/golden/golden.hpp in
// DIR from the engine as it is now (a deliberate act: review the diff). --new-bed also settles a
// new input bed; --missing writes only the cases that have no file yet (new cases, the stored
// ones left as they are).
#include <cstdio>
#include <cstring>

#include "../golden.hpp"

using namespace shields;

int main(int argc, char** argv) {
  const bool new_bed = argc == 3 && std::strcmp(argv[2], "--new-bed") == 0;
  const bool missing = argc == 3 && std::strcmp(argv[2], "--missing") == 0;
  if (argc < 2 || argc > 3 || (argc == 3 && !new_bed && !missing)) {
    std::fprintf(stderr, "usage: make_golden DIR [--new-bed | --missing]\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const auto bed_path = dir / "dense_bed.txt";
  if (new_bed || !std::filesystem::exists(bed_path))
    test::write_text(bed_path, golden::format_table(golden::state_table(golden::settle_bed())));
  const State bed = golden::table_state(golden::read_table(bed_path));
  for (const auto& c : golden::cases()) {
    if (missing && std::filesystem::exists(dir / (c.name + ".txt"))) continue;
    test::write_text(dir / (c.name + ".txt"), golden::format_table(c.compute(bed)));
    std::printf("%s\n", c.name.c_str());
  }
  return 0;
}
