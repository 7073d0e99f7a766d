// Reading a catalog back: `shields catalog --csv` (export_csv) and its summary (catalog_summary).
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "shields/sweep/catalog.hpp"
#include "shields/sweep/catalog_statement.hpp"

namespace shields::sweep {

void export_csv(const std::filesystem::path& out_dir, std::ostream& os, bool with_blobs) {
  auto cat = Catalog::open(catalog_path(out_dir), false, true);
  std::vector<std::string> cols;
  for (const auto& c : column_table())
    if (with_blobs || (c.name != "config" && c.name != "summary")) cols.push_back(c.name);
  std::string sql = "SELECT ";
  for (const auto& c : cols) sql += c + ", ";
  sql.resize(sql.size() - 2);
  sql += " FROM runs ORDER BY plan_index";
  Stmt s(cat->handle(), sql);
  auto field = [](const std::string& v) {
    if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
    std::string q = "\"";
    for (char c : v) {
      if (c == '"') q += '"';
      q += c;
    }
    return q + "\"";
  };
  for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  while (s.step()) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      if (i) os << ",";
      const int c = static_cast<int>(i);
      switch (sqlite3_column_type(s.get(), c)) {
        case SQLITE_NULL: break;
        case SQLITE_INTEGER: os << sqlite3_column_int64(s.get(), c); break;
        case SQLITE_FLOAT: {
          double v = sqlite3_column_double(s.get(), c);
          if (std::isinf(v)) os << (v > 0 ? "inf" : "-inf");
          else os << fmt::format("{}", v);
          break;
        }
        default: os << field(s.text(c)); break;
      }
    }
    os << "\n";
  }
}

std::string catalog_summary(const std::filesystem::path& out_dir) {
  auto cat = Catalog::open(catalog_path(out_dir), false, true);
  std::string out = fmt::format("catalog {}\n", catalog_path(out_dir).string());
  {
    Stmt s(cat->handle(), "SELECT value FROM meta WHERE key='plan_file'");
    if (s.step()) out += fmt::format("plan: {}\n", s.text(0));
  }
  int total = 0;
  {
    Stmt s(cat->handle(), "SELECT state, COUNT(*) FROM runs GROUP BY state ORDER BY state");
    std::string line;
    while (s.step()) {
      int n = sqlite3_column_int(s.get(), 1);
      total += n;
      line += fmt::format("  {}: {}\n", s.text(0), n);
    }
    out += fmt::format("runs: {}\n{}", total, line);
  }
  {
    // A run is finished iff its summary.json exists (docs/sweep.md): done runs whose file is gone
    // are counted apart, as the next `shields sweep` will run them again.
    Stmt s(cat->handle(), "SELECT id FROM runs WHERE state='done' ORDER BY plan_index");
    std::vector<std::string> missing;
    std::error_code ec;
    while (s.step())
      if (!std::filesystem::exists(out_dir / "runs" / s.text(0) / "summary.json", ec))
        missing.push_back(s.text(0));
    if (!missing.empty())
      out += fmt::format("  of the done runs, {} have no summary.json (first: {}): the next "
                         "`shields sweep` runs them again\n",
                         missing.size(), missing.front());
  }
  {
    Stmt s(cat->handle(), "SELECT step, protocol, status, COUNT(*) FROM runs WHERE state='done' "
                          "GROUP BY step, protocol, status ORDER BY MIN(step_index), status");
    bool any = false;
    while (s.step()) {
      if (!any) out += "done by step and status:\n", any = true;
      out += fmt::format("  {} (protocol {}): {} {}\n", s.text(0), s.text(1), s.text(2),
                         sqlite3_column_int(s.get(), 3));
    }
  }
  {
    Stmt s(cat->handle(), "SELECT id, state, error FROM runs WHERE state IN ('failed','skipped') "
                          "ORDER BY plan_index LIMIT 20");
    bool any = false;
    while (s.step()) {
      if (!any) out += "failed and skipped runs:\n", any = true;
      out += fmt::format("  {} {}: {}\n", s.text(0), s.text(1), s.text(2));
    }
  }
  return out;
}

double catalog_cpu_seconds(const std::filesystem::path& out_dir) {
  auto cat = Catalog::open(catalog_path(out_dir), false, true);
  Stmt s(cat->handle(), "SELECT COALESCE(SUM(cpu_seconds), 0) FROM runs");
  return s.step() ? sqlite3_column_double(s.get(), 0) : 0.0;
}

}  // namespace shields::sweep
