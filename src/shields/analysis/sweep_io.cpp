// Reading sweep catalogs and run files for sweep_analysis.cpp.
#include <sqlite3.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "shields/analysis/sweep_analysis.hpp"
#include "shields/analysis/sweep_io.hpp"
#include "shields/model/params.hpp"
#include "shields/sqlite/read_only.hpp"
#include "shields/model/model.hpp"
#include "shields/model/result_schema.hpp"

namespace shields::analysis {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

namespace {

// The parameters that define the measurement besides the system's key (RunRecord::settings), as
// (column, value): the rows of the parameter table that say so (ParamSpec::measurement), every
// run's, the coupled fluid's and each protocol's; a column missing from an older catalog is left
// out.
class SettingsColumns {
 public:
  explicit SettingsColumns(const std::map<std::string, int>& index) {
    for (const ParamSpec& spec : parameter_table()) {
      if (spec.measurement.empty()) continue;
      const auto it = index.find(spec.key);
      if (it == index.end()) continue;
      if (spec.measurement == "all") common_.emplace_back(spec.key, it->second);
      else if (spec.measurement == "coupled") coupled_.emplace_back(spec.key, it->second);
      else by_protocol_[spec.measurement].emplace_back(spec.key, it->second);
    }
  }

  std::vector<std::pair<std::string, std::string>> of(sqlite3_stmt* st, const std::string& protocol,
                                                      bool coupled) const {
    std::vector<std::pair<std::string, std::string>> out;
    auto add = [&](const Cols& cols) {
      for (const auto& [name, c] : cols) {
        const unsigned char* t = sqlite3_column_text(st, c);
        out.emplace_back(name, t ? reinterpret_cast<const char*>(t) : "");
      }
    };
    add(common_);
    if (coupled) add(coupled_);
    if (const auto it = by_protocol_.find(protocol); it != by_protocol_.end()) add(it->second);
    return out;
  }

 private:
  using Cols = std::vector<std::pair<std::string, int>>;
  Cols common_, coupled_;
  std::map<std::string, Cols> by_protocol_;
};

}  // namespace

std::vector<RunRecord> read_catalog(const fs::path& sweep_dir) {
  const fs::path file = sweep_dir / "catalog.sqlite";
  std::error_code ec;
  if (!fs::exists(file, ec))
    throw std::runtime_error(
        fmt::format("read_catalog: no catalog at '{}' (is this a sweep directory?)", file.string()));
  const sqlite::ReadOnly opened = sqlite::open_read_only(file);
  sqlite3* db = opened.db;
  if (opened.rc != SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error(
        fmt::format("read_catalog: cannot open '{}': {}", file.string(), opened.message));
  }
  sqlite3_stmt* st = nullptr;
  const char* sql = "SELECT * FROM runs WHERE state = 'done' ORDER BY plan_index";
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
    std::string msg = sqlite3_errmsg(db);
    sqlite3_close(db);
    throw std::runtime_error(
        fmt::format("read_catalog: '{}' has no readable runs table: {}", file.string(), msg));
  }
  // Columns by name: parameters by their key, results by their column in the result schema.
  std::map<std::string, int> index;
  for (int c = 0; c < sqlite3_column_count(st); ++c) index[sqlite3_column_name(st, c)] = c;
  auto col = [&](const std::string& name) {
    const auto it = index.find(name);
    if (it == index.end()) {
      sqlite3_finalize(st);
      sqlite3_close(db);
      throw std::runtime_error(
          fmt::format("read_catalog: '{}' has no column '{}'", file.string(), name));
    }
    return it->second;
  };
  auto result = [&](const std::string& path) { return col(result_field(path)->column); };
  const int c_id = col("id"), c_step = col("step"), c_protocol = col("protocol"),
            c_status = result("status"), c_upstream = col("upstream"), c_output = col("output"),
            c_refd = col("reference_diameter"), c_replica = col("replica"), c_seed = col("seed"),
            c_n = col("n"), c_width = col("width"), c_theta = col("theta"),
            c_gamma = col("gamma"), c_b = col("b"), c_rep = col("rep_factor"),
            c_tmax = col("t_max"), c_ramp = col("ramp_fraction"),
            c_theta_start = col("theta_start"), c_t_stop = result("results.t_stop"),
            c_theta_f = result("results.theta_failure"),
            c_depth = result("results.failure_depth"),
            c_t_m = result("results.mobilization_time"),
            c_time = result("simulated_time"), c_re = result("reynolds"),
            c_wall = result("performance.wall_seconds");
  // Columns of the coupled fluid: absent from catalogs written before it.
  auto optional_col = [&](const std::string& name) {
    const auto it = index.find(name);
    return it == index.end() ? -1 : it->second;
  };
  const int c_fluid = optional_col("fluid_profile"), c_s = optional_col("density_ratio"),
            c_ga = optional_col("galileo");
  const SettingsColumns settings(index);
  auto text = [&](int c) {
    const unsigned char* t = sqlite3_column_text(st, c);
    return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
  };
  auto real = [&](int c) {
    return sqlite3_column_type(st, c) == SQLITE_NULL ? kNaN : sqlite3_column_double(st, c);
  };
  std::vector<RunRecord> out;
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    RunRecord r;
    r.sweep = sweep_dir.string();
    r.id = text(c_id);
    r.step = text(c_step);
    r.protocol = text(c_protocol);
    r.status = text(c_status);
    r.upstream = text(c_upstream);
    r.dir = sweep_dir / text(c_output);
    r.reference_diameter = text(c_refd);
    r.replica = sqlite3_column_int(st, c_replica);
    r.seed = sqlite3_column_int64(st, c_seed);
    r.n = sqlite3_column_int64(st, c_n);
    r.width = real(c_width);
    r.theta = real(c_theta);
    r.gamma = real(c_gamma);
    r.b = real(c_b);
    r.rep_factor = real(c_rep);
    r.t_max = real(c_tmax);
    r.ramp_fraction = real(c_ramp);
    r.theta_start = real(c_theta_start);
    r.t_stop = real(c_t_stop);
    r.theta_failure = real(c_theta_f);
    r.failure_depth = real(c_depth);
    r.mobilization_time = real(c_t_m);
    r.simulated_time = real(c_time);
    r.reynolds = real(c_re);
    r.wall_seconds = real(c_wall);
    if (c_fluid >= 0 && c_s >= 0 && c_ga >= 0 && text(c_fluid) == "mixing_length") {
      r.density_ratio = real(c_s);
      r.galileo = real(c_ga);
      r.gamma = Model::coupled_gamma(r.density_ratio, r.galileo);
    }
    r.settings = settings.of(st, r.protocol, r.density_ratio > 0);
    out.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) {
    std::string msg = sqlite3_errmsg(db);
    sqlite3_close(db);
    throw std::runtime_error(fmt::format("read_catalog: reading '{}': {}", file.string(), msg));
  }
  sqlite3_close(db);
  return out;
}

namespace detail {

CsvTable read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot read '{}'", path.string()));
  CsvTable t;
  std::string line;
  auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::string cur;
    for (char c : s) {
      if (c == ',') {
        f.push_back(cur);
        cur.clear();
      } else if (c != '\r') {
        cur += c;
      }
    }
    f.push_back(cur);
    return f;
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (t.header.empty()) {
      t.header = split(line);
      continue;
    }
    auto f = split(line);
    f.resize(t.header.size());
    t.rows.push_back(std::move(f));
  }
  if (t.header.empty()) throw std::runtime_error(fmt::format("'{}' has no header", path.string()));
  return t;
}

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

double CsvTable::number(std::size_t row, int col) const {
  if (col < 0) return kNaN;
  const std::string& s = rows[row][static_cast<std::size_t>(col)];
  if (s.empty()) return kNaN;
  try {
    return std::stod(s);
  } catch (...) {
    return kNaN;
  }
}

std::vector<double> CsvTable::numbers(const std::string& name) const {
  const int c = column(name);
  std::vector<double> v(rows.size(), kNaN);
  for (std::size_t i = 0; i < rows.size(); ++i) v[i] = number(i, c);
  return v;
}

std::string format_number(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.12g}", v);
}

void Table::write(const fs::path& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(fmt::format("cannot write '{}'", path.string()));
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      std::string cell = r[i];
      if (cell.find_first_of(",\"\n") != std::string::npos) {
        std::string q = "\"";
        for (char c : cell) q += c == '"' ? std::string("\"\"") : std::string(1, c);
        cell = q + "\"";
      }
      out << (i ? "," : "") << cell;
    }
    out << '\n';
  }
  if (!out) throw std::runtime_error(fmt::format("error writing '{}'", path.string()));
}

}  // namespace detail
}  // namespace shields::analysis
