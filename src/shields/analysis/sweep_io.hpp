#pragma once
// Small CSV helpers shared by the sweep analysis (internal).
#include <filesystem>
#include <string>
#include <vector>

namespace shields::analysis::detail {

// A CSV file with one header line ('#' lines skipped), cells as text.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const;           // -1 if absent
  double number(std::size_t row, int col) const;       // NaN for empty / absent / not a number
  std::vector<double> numbers(const std::string& name) const;
};
CsvTable read_csv(const std::filesystem::path& path);

// 12 significant digits; NaN as an empty cell.
std::string format_number(double v);

// A tidy output table.
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  void write(const std::filesystem::path& path) const;
};

}  // namespace shields::analysis::detail
